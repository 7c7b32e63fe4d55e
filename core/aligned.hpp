// 64-byte aligned, fixed-size arrays: allocated once, never resized in a hot loop.
#pragma once
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <new>

#include <sys/mman.h>
#include <utility>

namespace airlane::core {

template <class T>
class AlignedVec {
 public:
  AlignedVec() = default;
  explicit AlignedVec(std::size_t n, T fill = T()) { assign(n, fill); }
  AlignedVec(const AlignedVec& o) { *this = o; }
  AlignedVec(AlignedVec&& o) noexcept { swap(o); }
  AlignedVec& operator=(const AlignedVec& o) {
    if (this != &o) {
      allocate(o.size_);
      if (o.size_) std::memcpy(data_, o.data_, o.size_ * sizeof(T));
    }
    return *this;
  }
  AlignedVec& operator=(AlignedVec&& o) noexcept {
    swap(o);
    return *this;
  }
  ~AlignedVec() { std::free(data_); }

  // size in elements; the byte size is rounded up to whole cache lines
  void assign(std::size_t n, T fill) {
    allocate(n);
    for (std::size_t i = 0; i < n; ++i) data_[i] = fill;
  }
  void fill(T v) {
    for (std::size_t i = 0; i < size_; ++i) data_[i] = v;
  }
  T* data() { return data_; }
  const T* data() const { return data_; }
  std::size_t size() const { return size_; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  void swap(AlignedVec& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(size_, o.size_);
  }

 private:
  void allocate(std::size_t n) {
    std::free(data_);
    data_ = nullptr;
    size_ = n;
    if (n == 0) return;
    // large arrays on 2 MiB boundaries with transparent huge pages: the SoA rows are far apart,
    // and 4 KiB pages would cost a TLB miss per row
    constexpr std::size_t kHuge = std::size_t(2) << 20;
    std::size_t bytes = (n * sizeof(T) + 63) / 64 * 64;
    std::size_t align = bytes >= kHuge ? kHuge : 64;
    bytes = (bytes + align - 1) / align * align;
    data_ = static_cast<T*>(std::aligned_alloc(align, bytes));
    if (!data_) throw std::bad_alloc();
    if (align == kHuge) ::madvise(data_, bytes, MADV_HUGEPAGE);
  }
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace airlane::core
