// Small constructors shared by the tests.
#pragma once

#include "mcpc/math/types.hpp"

namespace mcpc::test {

/// A 6-vector from its elements (wrenches [f; n], gains diag(...)).
inline Vector6d v6(double a, double b, double c, double d, double e, double f) {
  Vector6d v;
  v << a, b, c, d, e, f;
  return v;
}

}  // namespace mcpc::test
