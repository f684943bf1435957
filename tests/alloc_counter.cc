#include "tests/alloc_counter.h"

#include <cstdlib>

// glibc: the executable's malloc family replaces the C library's, and operator new and Eigen's
// allocator both end up here. The real work is done by glibc's __libc_* entry points.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
}

namespace {
thread_local std::size_t g_count = 0;
thread_local int g_depth = 0;
inline void Count() {
  if (g_depth > 0) ++g_count;
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  Count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  Count();
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  Count();
  return __libc_realloc(p, n);
}
}

namespace myolive::testing {

std::size_t AllocationCount() { return g_count; }
CountAllocations::CountAllocations() : start_(g_count) { ++g_depth; }
CountAllocations::~CountAllocations() { --g_depth; }
std::size_t CountAllocations::count() const { return g_count - start_; }

}  // namespace myolive::testing
