// Heap-allocation counter for tests: every executable that links mcpc_test_support has malloc,
// calloc, realloc, memalign, posix_memalign and aligned_alloc replaced by counting wrappers around
// glibc's implementation (operator new in libstdc++ goes through malloc, Eigen's aligned allocator
// too), so a scope can assert that the code it ran allocated nothing. Under AddressSanitizer the
// same count comes from the sanitizer's allocation hooks (see alloc_counter.cpp).
#pragma once

#include <cstddef>

namespace mcpc::test {

/// Number of heap allocations made by this process so far (all threads).
std::size_t allocation_count() noexcept;

/// True when built with AddressSanitizer: allocations are then counted through the sanitizer's
/// malloc hooks instead of replacing malloc (which would bypass or clash with its allocator).
bool allocation_counter_uses_sanitizer_hooks() noexcept;

/// Counts the allocations made between construction and count().
class AllocationScope {
 public:
  AllocationScope() noexcept : start_(allocation_count()) {}
  std::size_t count() const noexcept { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace mcpc::test
