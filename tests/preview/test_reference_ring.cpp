#include <gtest/gtest.h>

#include "common/alloc_counter.hpp"
#include "mcpc/preview/reference_ring.hpp"

TEST(ReferenceRing, WindowIsContiguousAndOldestFirst) {
  mcpc::ReferenceRing<2> ring(5);
  EXPECT_THROW(mcpc::ReferenceRing<2>(0), std::invalid_argument);
  for (int i = 0; i < 23; ++i) {
    ring.push(Eigen::Vector2d(i, -i));
    const int size = std::min(i + 1, 5);
    ASSERT_EQ(ring.size(), size);
    const int oldest = i + 1 - size;
    for (int j = 0; j < size; ++j) {
      EXPECT_EQ(ring.row(0)[j], oldest + j);
      EXPECT_EQ(ring.row(1)[j], -(oldest + j));
      EXPECT_EQ(ring.sample(j)(0), oldest + j);
    }
    EXPECT_EQ(ring.newest()(0), i);
  }
  ring.clear();
  EXPECT_EQ(ring.size(), 0);
}

TEST(ReferenceRing, PushAllocatesNothing) {
  mcpc::ReferenceRing<12> ring(401);
  Eigen::Matrix<double, 12, 1> s = Eigen::Matrix<double, 12, 1>::Ones();
  mcpc::test::AllocationScope scope;
  for (int i = 0; i < 2000; ++i)
    ring.push(s * i);
  EXPECT_EQ(scope.count(), 0u);
}
