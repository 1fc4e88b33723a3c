// Turns libFuzzer's byte string into the numbers a fuzz target needs. Every read is defined on
// any input: past the end the reads return the low end of their range (0 bytes), so short inputs
// are valid. adversarial() mixes ordinary magnitudes with the values that break numerics: 0, -0,
// subnormals, 1e+-300, DBL_MAX, NaN, +-inf and raw bit patterns.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

namespace mcpc::fuzz {

class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}

  std::size_t remaining() const noexcept { return size_ - pos_; }

  std::uint8_t byte() noexcept { return pos_ < size_ ? data_[pos_++] : 0; }

  bool flag() noexcept { return (byte() & 1) != 0; }

  /// Integer in [lo, hi] (lo <= hi).
  int integer(int lo, int hi) noexcept {
    const unsigned span = static_cast<unsigned>(hi - lo) + 1u;
    unsigned v = static_cast<unsigned>(byte()) | (static_cast<unsigned>(byte()) << 8);
    return lo + static_cast<int>(v % span);
  }

  /// Uniform-ish in [0, 1] from 16 bits.
  double unit() noexcept {
    const unsigned v = static_cast<unsigned>(byte()) | (static_cast<unsigned>(byte()) << 8);
    return static_cast<double>(v) / 65535.0;
  }

  /// In [lo, hi].
  double real(double lo, double hi) noexcept { return lo + (hi - lo) * unit(); }

  /// A double from a raw 8-byte pattern (any value, NaN and inf included).
  double raw() noexcept {
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i)
      bits |= static_cast<std::uint64_t>(byte()) << (8 * i);
    double v = 0.0;
    std::memcpy(&v, &bits, sizeof(v));
    return v;
  }

  /// Mostly ordinary values in [-scale, scale], sometimes the extremes.
  double adversarial(double scale = 1.0) noexcept {
    const int kind = byte();
    if (kind < 160) return real(-scale, scale);
    switch (kind % 16) {
      case 0:
        return 0.0;
      case 1:
        return -0.0;
      case 2:
        return std::numeric_limits<double>::denorm_min() * (1 + byte());
      case 3:
        return std::numeric_limits<double>::max() * (flag() ? 1.0 : -1.0);
      case 4:
        return std::numeric_limits<double>::quiet_NaN();
      case 5:
        return std::numeric_limits<double>::infinity();
      case 6:
        return -std::numeric_limits<double>::infinity();
      case 7:
        return raw();
      case 8:
        return std::numeric_limits<double>::min() * real(-4.0, 4.0);
      default:  // a power of ten anywhere in the double range, either sign
        return (flag() ? 1.0 : -1.0) * std::pow(10.0, real(-300.0, 300.0));
    }
  }

  /// A finite value whose magnitude spans many decades: sign * 10^[lo_exp, hi_exp].
  double magnitude(double lo_exp, double hi_exp) noexcept {
    return (flag() ? 1.0 : -1.0) * std::pow(10.0, real(lo_exp, hi_exp));
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace mcpc::fuzz
