// Counts heap allocations made by the current thread while a LimitMalloc is alive (in the
// spirit of Drake's LimitMalloc): the per-frame path must allocate nothing.
#pragma once

#include <cstddef>

namespace myolive::testing {

std::size_t AllocationCount();  // allocations by this thread while counting was on

class CountAllocations {
 public:
  CountAllocations();
  ~CountAllocations();
  std::size_t count() const;

 private:
  std::size_t start_;
};

}  // namespace myolive::testing
