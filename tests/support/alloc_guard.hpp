#pragma once
/// \file
/// Counts heap allocations in the calling thread, to prove a code path allocates nothing.
/// Linking rwbc_test_support interposes the C allocator of the test binary (operator new under
/// ASan).

#include <cstddef>

namespace rwbc::test {

/// Number of operator-new calls made by this thread while counting was enabled.
std::size_t AllocationCount();

/// While alive, allocations of this thread are counted (nesting is allowed).
class CountAllocations {
 public:
  CountAllocations();
  ~CountAllocations();
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  /// Allocations made by this thread since construction.
  [[nodiscard]] std::size_t count() const;

 private:
  std::size_t start_{0};
};

}  // namespace rwbc::test
