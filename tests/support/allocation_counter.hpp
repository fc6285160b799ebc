#pragma once
// A counting replacement of the global operator new/delete, so that "no allocation per
// step/tick/query" covers std containers as well as Eigen (EIGEN_RUNTIME_NO_MALLOC sees only
// Eigen's own allocations).
//
// Include this header in exactly ONE translation unit of a test executable (the replacement
// operators are ordinary, non-inline definitions). Every test .cpp is its own executable
// here, so including it at the top of the test file is right.

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace tec::test {

inline std::atomic<long>& allocation_counter() {
  static std::atomic<long> count{0};
  return count;
}

/// Global allocations so far in this process.
inline long allocation_count() { return allocation_counter().load(std::memory_order_relaxed); }

}  // namespace tec::test

// The replacements pair malloc with free; g++ cannot see that they replace the global
// operators and warns about new/free mismatches where it inlines them.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t size) {
  tec::test::allocation_counter().fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  if (void* p = std::malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
