// Percentiles and the median of a sample, for run reports and tools (not the real-time path: they
// copy the values). Each definition is one of numpy.percentile's, named by its `method`; like
// numpy, a NaN among the values gives NaN (a sort or a selection with NaN would return an
// arbitrary value as if it were one of the order statistics).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace mcpc::math {

/// Which sample the p-th percentile of n sorted samples v_0 <= ... <= v_(n-1) is.
enum class PercentileMethod {
  /// Nearest rank: the smallest sample with at least p % of the samples at or below it, v_(i - 1)
  /// with i = ceil(p n / 100) (at least 1). numpy.percentile(method="inverted_cdf").
  kNearestRank,
  /// The sample nearest to the linear position g = p (n - 1) / 100: v_i with i = floor(g + 1/2).
  /// numpy.percentile(method="nearest") where g is not a half-integer; at a half-integer numpy
  /// takes the even index, this the upper one (numpy's method="higher" there). At p = 50: the
  /// median of an odd count, the upper of the two middle samples of an even count.
  kNearestIndex,
};

/// The p-th percentile (p in [0, 100]) of `values` by `method`: one of the values. NaN if a value
/// is NaN, if there is no value, or if p is outside [0, 100] (or NaN). O(n).
inline double percentile(std::vector<double> values, double p, PercentileMethod method) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = values.size();
  if (n == 0 || !(p >= 0.0 && p <= 100.0)) return kNaN;
  for (double v : values) {
    if (std::isnan(v)) return kNaN;
  }
  std::size_t i = 0;
  if (method == PercentileMethod::kNearestRank) {
    const double rank = std::ceil(p / 100.0 * static_cast<double>(n));
    i = static_cast<std::size_t>(std::max(rank, 1.0)) - 1;
  } else {
    i = static_cast<std::size_t>(p / 100.0 * static_cast<double>(n - 1) + 0.5);
  }
  i = std::min(i, n - 1);
  const auto at = values.begin() + static_cast<std::ptrdiff_t>(i);
  std::nth_element(values.begin(), at, values.end());
  return *at;
}

/// The median as percentile(values, 50, PercentileMethod::kNearestIndex): the middle value of an
/// odd count, the upper of the two middle values of an even count (numpy.median averages them).
inline double median(std::vector<double> values) {
  return percentile(std::move(values), 50.0, PercentileMethod::kNearestIndex);
}

}  // namespace mcpc::math
