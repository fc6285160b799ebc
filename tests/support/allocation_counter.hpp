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

inline std::atomic<std::size_t>& largest_allocation_slot() {
  static std::atomic<std::size_t> largest{0};
  return largest;
}
/// The largest single allocation (bytes) since the last reset_largest_allocation().
inline std::size_t largest_allocation() { return largest_allocation_slot().load(std::memory_order_relaxed); }
inline void reset_largest_allocation() { largest_allocation_slot().store(0, std::memory_order_relaxed); }

}  // namespace tec::test

// The replacements pair malloc with free; g++ cannot see that they replace the global
// operators and warns about new/free mismatches where it inlines them.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

// Every form is replaced (plain, array, nothrow, aligned, sized): a form left to the runtime
// would pair the runtime's allocation with this file's free (or the reverse), which
// AddressSanitizer reports as alloc-dealloc-mismatch.
namespace tec::test::detail {
inline void note_size(std::size_t size) noexcept {
  auto& largest = largest_allocation_slot();
  std::size_t seen = largest.load(std::memory_order_relaxed);
  while (size > seen && !largest.compare_exchange_weak(seen, size, std::memory_order_relaxed)) {
  }
}
inline void* counted_allocation(std::size_t size) noexcept {
  allocation_counter().fetch_add(1, std::memory_order_relaxed);
  note_size(size);
  return std::malloc(size == 0 ? 1 : size);
}
inline void* counted_aligned_allocation(std::size_t size, std::align_val_t alignment) noexcept {
  allocation_counter().fetch_add(1, std::memory_order_relaxed);
  note_size(size);
  const auto align = static_cast<std::size_t>(alignment);
  // aligned_alloc wants a size that is a multiple of the alignment.
  const std::size_t rounded = size == 0 ? align : (size + align - 1) / align * align;
  if (rounded < size) return nullptr;  // the rounding overflowed
  return std::aligned_alloc(align, rounded);
}
}  // namespace tec::test::detail

void* operator new(std::size_t size) {
  if (void* p = tec::test::detail::counted_allocation(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return tec::test::detail::counted_allocation(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return tec::test::detail::counted_allocation(size);
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  if (void* p = tec::test::detail::counted_aligned_allocation(size, alignment)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  return operator new(size, alignment);
}
void* operator new(std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return tec::test::detail::counted_aligned_allocation(size, alignment);
}
void* operator new[](std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return tec::test::detail::counted_aligned_allocation(size, alignment);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
