// FixedRing<T, N>: a first-in first-out ring of at most N values in place — no heap, the
// capacity a compile-time fact — for the hosts' real-time paths (a tick allocates nothing).
//
// Contract: index 0 is the front (the oldest value), size() - 1 the back. push_back() on a
// full ring, and pop_front(), front(), back() or an index >= size() on too small a ring,
// are the caller's bugs (asserted in debug builds): the callers that can meet a full ring
// decide what it means for them (drop the new value, or pop the oldest to keep the newest).
#pragma once

#include <array>
#include <cassert>
#include <cstddef>

namespace rig::util {

template <class T, std::size_t N>
class FixedRing {
  static_assert(N > 0, "a ring holds at least one value");

 public:
  static constexpr std::size_t capacity() { return N; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == N; }

  void push_back(const T& value) {
    assert(!full());
    slots_[slot(size_)] = value;
    ++size_;
  }
  void pop_front() {
    assert(!empty());
    head_ = slot(1);
    --size_;
  }
  // Removes the value at `index`, keeping the order of the others.
  void erase(std::size_t index) {
    assert(index < size_);
    for (std::size_t i = index; i + 1 < size_; ++i) slots_[slot(i)] = slots_[slot(i + 1)];
    --size_;
  }
  void clear() { head_ = size_ = 0; }

  T& front() { return (*this)[0]; }
  const T& front() const { return (*this)[0]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& back() const { return (*this)[size_ - 1]; }
  T& operator[](std::size_t index) {
    assert(index < size_);
    return slots_[slot(index)];
  }
  const T& operator[](std::size_t index) const {
    assert(index < size_);
    return slots_[slot(index)];
  }

 private:
  std::size_t slot(std::size_t index) const { return (head_ + index) % N; }

  std::array<T, N> slots_{};
  std::size_t head_ = 0;  // the slot of the front value
  std::size_t size_ = 0;
};

}  // namespace rig::util
