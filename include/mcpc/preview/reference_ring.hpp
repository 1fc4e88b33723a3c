// Fixed-capacity ring of horizon reference samples whose window is always contiguous.
//
// Every sample is written twice, at slot w and w + capacity, so the `capacity` newest samples
// are the contiguous columns [head, head + capacity) in oldest-first order, whatever the head. A
// control cycle therefore reads each reference row as one contiguous array (a dot product with
// the preview gains) and writes only the samples that are new (the paper recomputes all 400
// samples each cycle, 22 us in Table IV). Storage is row-major so a row is contiguous.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>
#include <stdexcept>
#include <string>

namespace mcpc {

template <int Rows>
class ReferenceRing {
 public:
  using Sample = Eigen::Matrix<double, Rows, 1>;

  /// Allocates 2 x capacity samples once. Throws std::invalid_argument if capacity < 1.
  explicit ReferenceRing(int capacity) : cap_(capacity) {
    if (capacity < 1) {
      throw std::invalid_argument("ReferenceRing: invalid capacity = " + std::to_string(capacity));
    }
    data_.setZero(Rows, 2 * capacity);
  }

  void clear() noexcept {
    head_ = 0;
    size_ = 0;
  }

  /// Appends a sample; when full the oldest one is dropped. noexcept, no allocation.
  void push(const Sample& s) noexcept {
    const int w = (head_ + size_) % cap_;
    data_.col(w) = s;
    data_.col(w + cap_) = s;
    if (size_ < cap_) {
      ++size_;
    } else {
      head_ = (head_ + 1) % cap_;
    }
  }

  int size() const noexcept { return size_; }
  int capacity() const noexcept { return cap_; }
  bool full() const noexcept { return size_ == cap_; }

  /// Pointer to row r of the window: element j is the j-th oldest sample, j < size().
  const double* row(int r) const noexcept { return data_.data() + r * 2 * cap_ + head_; }
  /// The i-th oldest sample (0 = oldest), i < size().
  Sample sample(int i) const noexcept { return data_.col(head_ + i); }
  /// The newest sample (size() > 0).
  Sample newest() const noexcept { return data_.col(head_ + size_ - 1); }

 private:
  Eigen::Matrix<double, Rows, Eigen::Dynamic, Eigen::RowMajor> data_;
  int cap_;
  int head_ = 0;
  int size_ = 0;
};

}  // namespace mcpc
