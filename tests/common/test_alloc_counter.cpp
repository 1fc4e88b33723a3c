// The allocation counter must see allocations, or every "allocates nothing" test is vacuous.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <memory>
#include <vector>

#include "common/alloc_counter.hpp"

TEST(AllocationCounter, SeesNewMallocAndEigen) {
  {
    mcpc::test::AllocationScope scope;
    auto p = std::make_unique<double[]>(64);
    p[0] = 1.0;
    EXPECT_GE(scope.count(), 1u);
  }
  {
    mcpc::test::AllocationScope scope;
    std::vector<int> v(100, 1);
    EXPECT_GE(scope.count(), 1u) << v[0];
  }
  {
    mcpc::test::AllocationScope scope;
    Eigen::MatrixXd m = Eigen::MatrixXd::Identity(20, 20);
    EXPECT_GE(scope.count(), 1u) << m(0, 0);
  }
  {
    mcpc::test::AllocationScope scope;
    Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Identity();
    m *= 2.0;
    EXPECT_EQ(scope.count(), 0u) << m(0, 0);
  }
}
