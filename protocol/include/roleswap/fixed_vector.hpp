// A vector with its capacity fixed at compile time: the core's outputs never allocate.
#pragma once

#include <array>
#include <cstddef>

namespace roleswap {

template <class T, std::size_t Capacity>
class FixedVector {
 public:
  constexpr std::size_t size() const { return size_; }
  constexpr bool empty() const { return size_ == 0; }
  static constexpr std::size_t capacity() { return Capacity; }
  /// Appends; returns false (and drops the value) when full. The core sizes its outputs so that
  /// this never happens, and its tests check that.
  constexpr bool push_back(const T& v) {
    if (size_ == Capacity) return false;
    items_[size_++] = v;
    return true;
  }
  constexpr void clear() { size_ = 0; }
  constexpr T& operator[](std::size_t i) { return items_[i]; }
  constexpr const T& operator[](std::size_t i) const { return items_[i]; }
  constexpr T* begin() { return items_.data(); }
  constexpr T* end() { return items_.data() + size_; }
  constexpr const T* begin() const { return items_.data(); }
  constexpr const T* end() const { return items_.data() + size_; }

 private:
  std::array<T, Capacity> items_{};
  std::size_t size_ = 0;
};

}  // namespace roleswap
