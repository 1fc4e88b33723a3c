// Percentiles and the median (mcpc/math/stats.hpp) against numpy.percentile's definitions
// (tests/fixtures/math/percentiles.txt, scripts/gen_percentile_fixture.py), and NaN handling.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "common/fixture_reader.hpp"
#include "mcpc/math/stats.hpp"

namespace {

using mcpc::math::median;
using mcpc::math::percentile;
using mcpc::math::PercentileMethod;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Each percentile is one of the samples: equal to numpy's, not close to it.
TEST(Stats, PercentilesAreNumpysSampleForSample) {
  const auto cases =
      mcpc::test::read_fixture(MCPC_SOURCE_DIR "/tests/fixtures/math/percentiles.txt");
  ASSERT_EQ(cases.size(), 39u);
  int checked = 0;
  for (const auto& c : cases) {
    const std::vector<double>& values = c.values.at("values");
    const std::vector<double>& ps = c.values.at("p");
    const std::vector<double>& rank = c.values.at("inverted_cdf");
    const std::vector<double>& index = c.values.at("nearest_index");
    ASSERT_EQ(values.size(), static_cast<std::size_t>(c.dims.at(0))) << c.name;
    ASSERT_EQ(rank.size(), ps.size()) << c.name;
    ASSERT_EQ(index.size(), ps.size()) << c.name;
    for (std::size_t k = 0; k < ps.size(); ++k) {
      EXPECT_EQ(percentile(values, ps[k], PercentileMethod::kNearestRank), rank[k])
          << c.name << " p = " << ps[k] << " (numpy method=\"inverted_cdf\")";
      EXPECT_EQ(percentile(values, ps[k], PercentileMethod::kNearestIndex), index[k])
          << c.name << " p = " << ps[k] << " (numpy method=\"nearest\", halves up)";
      ++checked;
    }
  }
  EXPECT_EQ(checked, 39 * 25);
}

// The definitions on a small sample, by hand: nearest rank ceil(p n / 100), nearest index
// floor(p (n - 1) / 100 + 1/2), the upper middle for an even count.
TEST(Stats, SmallSampleByHand) {
  const std::vector<double> v = {4.0, 1.0, 3.0, 2.0};  // sorted: 1 2 3 4
  EXPECT_EQ(percentile(v, 0.0, PercentileMethod::kNearestRank), 1.0);
  EXPECT_EQ(percentile(v, 25.0, PercentileMethod::kNearestRank), 1.0);  // rank 1
  EXPECT_EQ(percentile(v, 26.0, PercentileMethod::kNearestRank), 2.0);  // rank ceil(1.04) = 2
  EXPECT_EQ(percentile(v, 50.0, PercentileMethod::kNearestRank), 2.0);
  EXPECT_EQ(percentile(v, 100.0, PercentileMethod::kNearestRank), 4.0);
  EXPECT_EQ(percentile(v, 50.0, PercentileMethod::kNearestIndex), 3.0);  // g = 1.5: up
  EXPECT_EQ(percentile(v, 49.0, PercentileMethod::kNearestIndex), 2.0);  // g = 1.47
  EXPECT_EQ(percentile(v, 100.0, PercentileMethod::kNearestIndex), 4.0);
  EXPECT_EQ(median(v), 3.0);
  EXPECT_EQ(median({5.0, -1.0, 2.0}), 2.0);
  EXPECT_EQ(median({7.0}), 7.0);
}

TEST(Stats, InfinitiesAreOrdered) {
  const std::vector<double> v = {kInf, 1.0, -kInf};
  EXPECT_EQ(percentile(v, 0.0, PercentileMethod::kNearestRank), -kInf);
  EXPECT_EQ(median(v), 1.0);
  EXPECT_EQ(percentile(v, 100.0, PercentileMethod::kNearestIndex), kInf);
}

// A NaN among the values, no value, or p outside [0, 100]: NaN, never a sample.
TEST(Stats, NanEmptyAndOutOfRangeGiveNan) {
  for (PercentileMethod m : {PercentileMethod::kNearestRank, PercentileMethod::kNearestIndex}) {
    for (double p : {0.0, 50.0, 100.0}) {
      EXPECT_TRUE(std::isnan(percentile({1.0, kNaN, 3.0}, p, m)));
      EXPECT_TRUE(std::isnan(percentile({kNaN}, p, m)));
      EXPECT_TRUE(std::isnan(percentile({1.0, 2.0, kNaN}, p, m)));  // NaN last
      EXPECT_TRUE(std::isnan(percentile({}, p, m)));
    }
    EXPECT_TRUE(std::isnan(percentile({1.0, 2.0}, -1e-9, m)));
    EXPECT_TRUE(std::isnan(percentile({1.0, 2.0}, 100.000001, m)));
    EXPECT_TRUE(std::isnan(percentile({1.0, 2.0}, kNaN, m)));
  }
  EXPECT_TRUE(std::isnan(median({2.0, kNaN, 1.0, 0.0})));
  EXPECT_TRUE(std::isnan(median({})));
}

}  // namespace
