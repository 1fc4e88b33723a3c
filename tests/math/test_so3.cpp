#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/LU>

#include "mcpc/math/so3.hpp"

using mcpc::Matrix3d;
using mcpc::Vector3d;
namespace so3 = mcpc::so3;

namespace {
Vector3d random_axis_angle(std::mt19937& rng, double max_angle) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, max_angle);
  Vector3d axis(n(rng), n(rng), n(rng));
  return axis.normalized() * u(rng);
}
}  // namespace

TEST(So3, HatVeeAndCross) {
  const Vector3d a(0.3, -1.2, 2.0), b(-0.7, 0.1, 0.4);
  EXPECT_LT((so3::hat(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_LT((so3::vee(so3::hat(a)) - a).norm(), 1e-15);
}

TEST(So3, ExpIsARotation) {
  std::mt19937 rng(1);
  for (int i = 0; i < 1000; ++i) {
    const Matrix3d r = so3::exp(random_axis_angle(rng, M_PI));
    EXPECT_LT((r * r.transpose() - Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
  }
}

// exp() against Rodrigues' formula in long double (sinl, cosl; 64-bit mantissa) on both sides of
// the 0.25 rad switch from the Taylor series to sin and cos. Each entry of R is a sum of three
// terms of size <= 1 rounded a few times in double: 4 eps (measured 0.5 eps).
TEST(So3, ExpMatchesRodriguesInLongDouble) {
  std::mt19937 rng(4);
  for (double max_angle : {1e-6, 1e-3, 0.1, 0.2499, 0.2501, 0.4, 2.0}) {
    for (int i = 0; i < 300; ++i) {
      const Vector3d a = random_axis_angle(rng, max_angle);
      const Matrix3d r = so3::exp(a);
      const long double t = std::sqrt(static_cast<long double>(a.squaredNorm()));
      const long double s = t > 0.0L ? sinl(t) / t : 1.0L;
      const long double c = t > 1e-4L ? (1.0L - cosl(t)) / (t * t) : 0.5L - t * t / 24.0L;
      const long double k[3][3] = {
          {0.0L, -a.z(), a.y()}, {a.z(), 0.0L, -a.x()}, {-a.y(), a.x(), 0.0L}};
      for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) {
          long double kk = 0.0L;
          for (int m = 0; m < 3; ++m)
            kk += k[row][m] * k[m][col];
          const long double ref = (row == col ? 1.0L : 0.0L) + s * k[row][col] + c * kk;
          EXPECT_LT(std::fabs(static_cast<double>(ref - r(row, col))),
                    4.0 * std::numeric_limits<double>::epsilon())
              << "angle " << a.norm() << " entry " << row << col;
        }
      }
    }
  }
}

// log(exp(a)) = a for |a| < pi, including the small-angle series branch and angles near pi.
TEST(So3, LogInvertsExp) {
  std::mt19937 rng(2);
  for (double max_angle : {1e-9, 1e-5, 1e-2, 1.0, 3.0, M_PI - 1e-7}) {
    for (int i = 0; i < 300; ++i) {
      Vector3d a = random_axis_angle(rng, max_angle);
      if (max_angle > 3.0) a = a.normalized() * max_angle;
      const Vector3d back = so3::log(so3::exp(a));
      // exp() rounds each entry by a few eps; log() must not amplify that at any angle. Near pi
      // sin(t) = |vee(R)| is ~pi - t and carries no precision (t / sin(t) vee(R) is off by
      // pi eps / (pi - t): 5e-9 at pi - 1e-7), so the axis comes from the symmetric part
      // (R + R^T) / 2 - cos(t) I = (1 - cos(t)) n n^T ~ 2 n n^T, well conditioned there, and the
      // angle from atan2: a few eps either way. 16 eps |a| (measured <= 6 eps).
      const double tol = 16.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, a.norm());
      EXPECT_LT((back - a).norm(), tol) << "angle " << a.norm();
    }
  }
}

// The small-angle series of log() (sin(t) < kLogSeriesSin, no atan2) against the atan2 formula
// t / sin(t) vee(R) in long double, on the same (rounded) matrices, at angles on both sides of
// the switch: the series is exact to below 4e-18 relative there, so both agree to the rounding
// of the double evaluation, a few eps relative (log(exp(a)) = a cannot test this: exp() rounds
// each entry to an absolute eps, which at 1e-3 rad is 1e-13 of the angle).
TEST(So3, LogSeriesMatchesTheAtan2FormulaAcrossTheSwitch) {
  std::mt19937 rng(4);
  const double t_switch = std::asin(so3::kLogSeriesSin);
  for (double f : {1e-6, 0.1, 0.5, 0.9, 0.999, 0.99999, 1.00001, 1.001, 1.1, 2.0, 10.0}) {
    for (int i = 0; i < 200; ++i) {
      const Vector3d a = random_axis_angle(rng, 1.0).normalized() * (f * t_switch);
      const Matrix3d r = so3::exp(a);
      long double w[3] = {0.5L * (static_cast<long double>(r(2, 1)) - r(1, 2)),
                          0.5L * (static_cast<long double>(r(0, 2)) - r(2, 0)),
                          0.5L * (static_cast<long double>(r(1, 0)) - r(0, 1))};
      const long double sin_t = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      const long double cos_t =
          0.5L * (static_cast<long double>(r(0, 0)) + r(1, 1) + r(2, 2) - 1.0L);
      const long double ratio = std::atan2(sin_t, cos_t) / sin_t;
      const Vector3d got = so3::log(r);
      double err2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double d = static_cast<double>(got(k) - ratio * w[k]);
        err2 += d * d;
      }
      EXPECT_LT(std::sqrt(err2), 4.0 * std::numeric_limits<double>::epsilon() * a.norm())
          << "angle " << a.norm() << " (switch at " << t_switch << ")";
    }
  }
}

TEST(So3, EulerZyxRoundTripAndConvention) {
  // Pure yaw of 90 deg maps x to y.
  const Matrix3d yaw = so3::from_euler_zyx(Vector3d(0, 0, M_PI / 2));
  EXPECT_LT((yaw * Vector3d::UnitX() - Vector3d::UnitY()).norm(), 1e-15);
  // R = Rz Ry Rx.
  const Vector3d e(0.3, -0.4, 1.1);
  const Matrix3d expected = so3::exp(Vector3d(0, 0, e.z())) * so3::exp(Vector3d(0, e.y(), 0)) *
                            so3::exp(Vector3d(e.x(), 0, 0));
  EXPECT_LT((so3::from_euler_zyx(e) - expected).norm(), 1e-14);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const Vector3d a(M_PI * u(rng), 0.5 * M_PI * 0.999 * u(rng), M_PI * u(rng));
    EXPECT_LT((so3::to_euler_zyx(so3::from_euler_zyx(a)) - a).norm(), 1e-9);
  }
}

// is_rotation accepts rotations up to the tolerance and nothing else: scaled, singular, reflected
// and non-finite matrices (1e300 I and 0 reached the controller as "finite" rotations).
TEST(So3, IsRotationAcceptsRotationsOnly) {
  const mcpc::Matrix3d r = mcpc::so3::from_euler_zyx(mcpc::Vector3d(0.3, -1.2, 2.5));
  EXPECT_TRUE(mcpc::so3::is_rotation(r));
  EXPECT_TRUE(mcpc::so3::is_rotation(mcpc::Matrix3d::Identity()));
  // ||R^T R - I||_F of (1 + d) R is about 2 sqrt(3) d: inside the 1e-6 tolerance for d = 1e-7,
  // outside for d = 1e-6.
  EXPECT_TRUE(mcpc::so3::is_rotation((1.0 + 1e-7) * r));
  EXPECT_FALSE(mcpc::so3::is_rotation((1.0 + 1e-6) * r));
  EXPECT_FALSE(mcpc::so3::is_rotation(1e300 * mcpc::Matrix3d::Identity()));
  EXPECT_FALSE(mcpc::so3::is_rotation(mcpc::Matrix3d::Zero()));
  EXPECT_FALSE(mcpc::so3::is_rotation(-r));  // det = -1
  mcpc::Matrix3d bad = r;
  bad(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(mcpc::so3::is_rotation(bad));
  bad(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(mcpc::so3::is_rotation(bad));
}
