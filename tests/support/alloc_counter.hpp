#pragma once
// Counts heap allocations made by the current thread, for tests that prove a real-time path
// allocates nothing (the idea of Eigen's test/nomalloc.cpp). Linking crest_test_support replaces
// the global operator new.

#include <cstddef>

namespace crest::test {

// Allocations by this thread since the program started.
std::size_t AllocationCount();

// Counts the allocations made while it lives.
class AllocationScope {
 public:
  AllocationScope() : start_(AllocationCount()) {}
  std::size_t allocations() const { return AllocationCount() - start_; }

 private:
  std::size_t start_;
};

}  // namespace crest::test
