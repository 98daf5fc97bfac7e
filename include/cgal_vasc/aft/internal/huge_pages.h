/// \file huge_pages.h
/// \brief Memory on transparent huge pages for the advancing-front mesher's structures (session 13):
/// a 2 MB-chunk arena for the grids' many small cell arrays and an allocator for the large arrays.
/// Not a public interface.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>
#include <type_traits>
#include <vector>
#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace cgal_vasc::aft::internal {

// Memory on transparent huge pages (session 13). The front's structures (the grids' cells, the
// faces, the heap, the per-point lists) are read at random over megabytes: with 4 KB pages most of
// those reads also miss the TLB (a two-level walk in a VM). huge_map returns `bytes` (a multiple of
// 2 MB) of anonymous memory aligned to 2 MB and advised MADV_HUGEPAGE (Linux, where the system's
// THP mode is "madvise" or "always"; elsewhere, or if the kernel refuses, plain memory).
constexpr std::size_t huge_page = std::size_t(2) << 20;
inline std::size_t huge_round(std::size_t bytes) { return (bytes + huge_page - 1) & ~(huge_page - 1); }
inline void* huge_map(std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const std::size_t len = bytes + huge_page;
  void* m = mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (m == MAP_FAILED) throw std::bad_alloc();
  char* const b = static_cast<char*>(m);
  char* const a = reinterpret_cast<char*>((reinterpret_cast<std::uintptr_t>(b) + huge_page - 1) & ~(huge_page - 1));
  if (a > b) munmap(b, static_cast<std::size_t>(a - b));
  if (b + len > a + bytes) munmap(a + bytes, static_cast<std::size_t>(b + len - (a + bytes)));
  madvise(a, bytes, MADV_HUGEPAGE); // advice: failure leaves ordinary pages
  return a;
#else
  return ::operator new(bytes, std::align_val_t(64));
#endif
}
inline void huge_unmap(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  munmap(p, bytes);
#else
  (void)bytes;
  ::operator delete(p, std::align_val_t(64));
#endif
}

// The allocator of the front's large arrays: an array of 1 MB or more on huge pages of its own
// (huge_map), a smaller one from operator new.
template <class T>
struct Huge_allocator {
  using value_type = T;
  static constexpr std::size_t min_bytes = huge_page / 2;
  Huge_allocator() = default;
  template <class U>
  Huge_allocator(const Huge_allocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= min_bytes) return static_cast<T*>(huge_map(huge_round(bytes)));
    return static_cast<T*>(::operator new(bytes, std::align_val_t(alignof(T))));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= min_bytes)
      huge_unmap(p, huge_round(bytes));
    else
      ::operator delete(p, std::align_val_t(alignof(T)));
  }
  friend bool operator==(const Huge_allocator&, const Huge_allocator&) { return true; }
  friend bool operator!=(const Huge_allocator&, const Huge_allocator&) { return false; }
};
template <class T>
using Huge_vector = std::vector<T, Huge_allocator<T>>;

// The arrays of the grids' cells (many small arrays that grow and shrink) carved from 2 MB chunks
// of huge pages: blocks of size classes 16, 24, 32, 48, 64, ... bytes (2^j and 3 x 2^(j-1): the
// capacities of a cell's array double, so arrays of 24-byte face entries and 32-byte point entries
// fill their blocks exactly), a free list per class; a block larger than a quarter chunk gets a
// mapping of its own. Memory returns to the system when the arena is destroyed (with its grid).
class Huge_arena {
public:
  Huge_arena() = default;
  Huge_arena(const Huge_arena&) = delete;
  Huge_arena& operator=(const Huge_arena&) = delete;
  ~Huge_arena() {
    for (const Chunk& c : m_chunks) huge_unmap(c.p, c.bytes);
  }
  void* allocate(std::size_t bytes) {
    const unsigned k = size_class(bytes);
    if (void* p = m_free[k]) {
      m_free[k] = *static_cast<void**>(p);
      return p;
    }
    const std::size_t b = class_bytes(k);
    if (b > huge_page / 4) {
      void* p = huge_map(huge_round(b));
      m_chunks.push_back({p, huge_round(b)});
      return p;
    }
    if (b > m_left) {
      m_next = static_cast<char*>(huge_map(huge_page));
      m_chunks.push_back({m_next, huge_page});
      m_left = huge_page; // the rest of the previous chunk (under a quarter) is not used
    }
    void* p = m_next;
    m_next += b;
    m_left -= b;
    return p;
  }
  void deallocate(void* p, std::size_t bytes) noexcept {
    const unsigned k = size_class(bytes);
    *static_cast<void**>(p) = m_free[k];
    m_free[k] = p;
  }
  // The block size of a request of `bytes` (public for the tests).
  static std::size_t block_bytes(std::size_t bytes) { return class_bytes(size_class(bytes)); }

private:
  // Class 2m: 16 x 2^m bytes; class 2m + 1: 24 x 2^m bytes (blocks of multiples of 8 bytes: every
  // block is 8-byte aligned).
  static std::size_t class_bytes(unsigned k) { return (k % 2 == 0 ? std::size_t(16) : std::size_t(24)) << (k / 2); }
  static unsigned size_class(std::size_t bytes) {
    if (bytes <= 16) return 0;
    unsigned j = 0; // 2^(j-1) < bytes <= 2^j, j >= 5
    while ((std::size_t(1) << j) < bytes) ++j;
    return (std::size_t(3) << (j - 2)) >= bytes ? 2 * (j - 5) + 1 : 2 * (j - 4);
  }
  struct Chunk {
    void* p;
    std::size_t bytes;
  };
  std::vector<Chunk> m_chunks;
  char* m_next = nullptr;
  std::size_t m_left = 0;
  void* m_free[128] = {};
};

// The allocator of a cell's array (from its grid's Huge_arena).
template <class T>
struct Arena_allocator {
  static_assert(alignof(T) <= 8, "Huge_arena blocks are 8-byte aligned");
  using value_type = T;
  Huge_arena* arena;
  explicit Arena_allocator(Huge_arena* a) noexcept : arena(a) {}
  template <class U>
  Arena_allocator(const Arena_allocator<U>& o) noexcept : arena(o.arena) {}
  T* allocate(std::size_t n) { return static_cast<T*>(arena->allocate(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { arena->deallocate(p, n * sizeof(T)); }
  friend bool operator==(const Arena_allocator& x, const Arena_allocator& y) { return x.arena == y.arena; }
  friend bool operator!=(const Arena_allocator& x, const Arena_allocator& y) { return x.arena != y.arena; }
};

// One cell of a grid: an array of trivially copyable entries carved from its grid's Huge_arena
// (session 14; 16 bytes: pointer, size, capacity; the arena is passed by the grid, not held by the
// cell, so the cells' header array is half that of a std::vector with an Arena_allocator (32
// bytes) and a scan's header loads touch half the lines).
// push_back / pop_back / back as std::vector's (the same entries in the same order); the capacity
// doubles from 2 (the arena's size classes fit 24 x 2^n and 32 x 2^n bytes exactly).
// The memory goes back with the arena (the grid's), so a cell needs no destructor.
template <class Entry>
class Arena_cell {
  static_assert(alignof(Entry) <= 8, "Huge_arena blocks are 8-byte aligned");
  static_assert(std::is_trivially_copyable<Entry>::value, "entries move by memcpy");

public:
  std::size_t size() const { return m_size; }
  bool empty() const { return m_size == 0; }
  const Entry* data() const { return m_data; }
  const Entry* begin() const { return m_data; }
  const Entry* end() const { return m_data + m_size; }
  Entry& operator[](std::size_t i) { return m_data[i]; }
  const Entry& operator[](std::size_t i) const { return m_data[i]; }
  Entry& back() { return m_data[m_size - 1]; }
  void pop_back() { --m_size; }
  void push_back(const Entry& e, Huge_arena& arena) {
    if (m_size == m_cap) grow(arena);
    m_data[m_size++] = e;
  }

private:
  void grow(Huge_arena& arena) {
    const std::uint32_t cap = m_cap == 0 ? 2 : 2 * m_cap;
    Entry* d = static_cast<Entry*>(arena.allocate(cap * sizeof(Entry)));
    if (m_size > 0) std::memcpy(static_cast<void*>(d), m_data, m_size * sizeof(Entry));
    if (m_cap > 0) arena.deallocate(m_data, m_cap * sizeof(Entry));
    m_data = d;
    m_cap = cap;
  }
  Entry* m_data = nullptr;
  std::uint32_t m_size = 0, m_cap = 0;
};

} // namespace cgal_vasc::aft::internal
