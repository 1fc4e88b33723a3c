// A running maximum that a NaN poisons: std::max(m, NaN) returns m, so an accumulator written
// with it passes a test whose every value is NaN. keep_max keeps the first NaN it sees.
#pragma once

#include <type_traits>

namespace mcpc::test {

/// m = max(m, v), except that m becomes NaN when v is NaN and stays NaN from then on.
template <class T, class U>
void keep_max(T& m, const U& v) {
  if constexpr (std::is_floating_point_v<T>) {
    if (m != m) return;  // already NaN
  }
  if (!(v <= m)) m = static_cast<T>(v);
}

}  // namespace mcpc::test
