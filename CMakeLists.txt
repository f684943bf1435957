cmake_minimum_required(VERSION 3.20)
project(myolive VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MYOLIVE_TESTS "Build the tests and benchmarks" OFF)
# The server runs where deploy/ builds it, so it may use that CPU's vector units: the filter's
# dense kernels are 2.5× faster with AVX2/AVX-512 and FMA (EKF-K correction 360 → 100–140 µs).
option(MYOLIVE_NATIVE "Compile for this machine's CPU (-march=native)" ON)
if(MYOLIVE_NATIVE)
  add_compile_options(-march=native)
  # GCC 12 reports false positives inside its own AVX headers when inlining Eigen's kernels.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized -Wno-array-bounds -Wno-stringop-overread)
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Eigen puts a product's blocking buffers on the stack up to this size, else on the heap: the
# EKF-D's 162-state products need ~210 kB, and the real-time path must not allocate (the
# pipeline thread's stack is 8 MB).
add_compile_definitions(EIGEN_STACK_ALLOCATION_LIMIT=1048576)
find_package(Protobuf 3.21 REQUIRED)

# Warnings for our own targets (generated Protobuf code is compiled without them).
add_library(myolive_warnings INTERFACE)
target_compile_options(myolive_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wno-missing-field-initializers)

add_subdirectory(proto)
add_subdirectory(formats)
add_subdirectory(storage)
add_subdirectory(server)
add_subdirectory(drivers)
add_subdirectory(studies)

if(MYOLIVE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
