// The 3 x 3 products on the coefficients (math/types.hpp, mcpc::detail::mat3_*) and the
// expressions rewritten on them (so3::exp, the wrench frame changes) against the Eigen expressions
// they replace. They are written in the order Eigen forms each sum so that the core's results do
// not change; without FMA contraction (the baseline x86-64 build) that order is exact and the
// results are equal to the bit. With FMA (an integrator's -march) Eigen's packets and the
// compiler's contraction of the plain sums may round differently: there the bound is a few units
// in the last place of the terms' magnitude.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "mcpc/hal/types.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/stabilizer/damping_control.hpp"

using mcpc::Matrix3d;
using mcpc::Vector3d;
using mcpc::Vector6d;
namespace detail = mcpc::detail;

namespace {

constexpr int kSamples = 20000;

// Equal to the bit without FMA; otherwise within 8 eps of `scale` (the sum of the |terms|: three
// products and two sums, each form rounding at most 3 times).
template <typename A, typename B>
void expect_same(const A& got, const B& want, double scale, const char* what, int sample) {
  for (Eigen::Index i = 0; i < got.size(); ++i) {
#if defined(__FMA__)
    EXPECT_LE(std::abs(got(i) - want(i)), 8.0 * 2.220446049250313e-16 * scale)
        << what << " sample " << sample << " entry " << i;
#else
    EXPECT_EQ(got(i), want(i)) << what << " sample " << sample << " entry " << i;
    (void)scale;
#endif
  }
}

struct Sample {
  Matrix3d a, b;
  Vector3d v, p;
  Vector6d w;
};

// Entries of mixed signs and magnitudes (2^-20 .. 2^20), so that the order of the sums matters:
// with values of one scale most orders round alike and a wrong order would go unnoticed.
Sample draw(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> e(-20, 20);
  auto x = [&]() { return std::ldexp(u(rng), e(rng)); };
  Sample s;
  for (int i = 0; i < 9; ++i) {
    s.a(i) = x();
    s.b(i) = x();
  }
  for (int i = 0; i < 3; ++i) {
    s.v(i) = x();
    s.p(i) = x();
  }
  for (int i = 0; i < 6; ++i)
    s.w(i) = x();
  return s;
}

// The largest sum of |terms| of an entry of a b, a^T b, a b^T, a v, a^T v: what the rounding of
// each is relative to.
double magnitude(const Sample& s) {
  const Matrix3d a = s.a.cwiseAbs(), b = s.b.cwiseAbs();
  const Vector3d v = s.v.cwiseAbs();
  return std::max({(a * b).maxCoeff(), (a.transpose() * b).maxCoeff(),
                   (a * b.transpose()).maxCoeff(), (a * v).maxCoeff(),
                   (a.transpose() * v).maxCoeff()});
}

}  // namespace

TEST(Small3, ProductsAreEigensProducts) {
  std::mt19937_64 rng(35);
  int order_matters = 0;  // samples where another order of the sums rounds differently
  for (int k = 0; k < kSamples; ++k) {
    const Sample s = draw(rng);
    const double sv = magnitude(s);
    expect_same(detail::mat3_vec(s.a, s.v.data()), Vector3d(s.a * s.v), sv, "a v", k);
    expect_same(detail::mat3t_vec(s.a, s.v.data()), Vector3d(s.a.transpose() * s.v), sv, "a^T v",
                k);
    const double sm = sv;
    expect_same(detail::mat3_mat3(s.a, s.b), Matrix3d(s.a * s.b), sm, "a b", k);
    expect_same(detail::mat3t_mat3(s.a, s.b), Matrix3d(s.a.transpose() * s.b), sm, "a^T b", k);
    expect_same(detail::mat3_mat3t(s.a, s.b), Matrix3d(s.a * s.b.transpose()), sm, "a b^T", k);
    const Vector3d naive(s.a(2, 0) * s.v(0) + s.a(2, 1) * s.v(1) + s.a(2, 2) * s.v(2),
                         s.a(2, 0) * s.v(0) + (s.a(2, 1) * s.v(1) + s.a(2, 2) * s.v(2)), 0.0);
    order_matters += naive(0) != naive(1) ? 1 : 0;
  }
  // The test can tell the orders apart: on these samples the two orders of a row differ often.
  EXPECT_GT(order_matters, kSamples / 10);
}

TEST(Small3, RewrittenExpressionsAreTheEigenExpressions) {
  std::mt19937_64 rng(36);
  for (int k = 0; k < kSamples; ++k) {
    const Sample s = draw(rng);
    const double sw = s.a.cwiseAbs().maxCoeff() *
                      (s.w.cwiseAbs().maxCoeff() + s.p.cwiseAbs().maxCoeff() * s.w.norm()) * 12.0;
    Vector6d to_limb;
    to_limb.head<3>() = s.a.transpose() * s.w.head<3>();
    to_limb.tail<3>() = s.a.transpose() * (s.w.tail<3>() - s.p.cross(s.w.head<3>()));
    expect_same(mcpc::world_wrench_to_limb_frame(s.w, s.p, s.a), to_limb, sw, "to limb", k);
    Vector6d to_world;
    to_world.head<3>() = s.a * s.w.head<3>();
    to_world.tail<3>() = s.a * s.w.tail<3>() + s.p.cross(to_world.head<3>());
    expect_same(mcpc::limb_wrench_to_world_frame(s.w, s.p, s.a), to_world, sw, "to world", k);
    mcpc::ForceTorqueReading ft;
    ft.force = s.w.head<3>();
    ft.moment = s.w.tail<3>();
    mcpc::SensorPlacement placement;
    placement.rotation = s.a;
    placement.position = s.p;
    Vector6d ft_limb;
    ft_limb.head<3>() = s.a * ft.force;
    ft_limb.tail<3>() = s.a * ft.moment + s.p.cross(ft_limb.head<3>());
    expect_same(mcpc::ft_to_limb_frame(ft, placement), ft_limb, sw, "F/T", k);
    // so3::exp against Rodrigues' formula as it was written, I + s K + c K K, both branches.
    const Vector3d axis = s.v.normalized() * std::ldexp(std::abs(s.a(0)), -(k % 4));
    const double t2 = axis.squaredNorm();
    double sn;
    double cs;
    if (t2 < 0.0625) {
      sn = 1.0 - t2 / 6.0 *
                     (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0))));
      cs = 0.5 * (1.0 - t2 / 12.0 *
                            (1.0 - t2 / 30.0 *
                                       (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0 * (1.0 - t2 / 132.0)))));
    } else {
      const double t = std::sqrt(t2);
      sn = std::sin(t) / t;
      cs = (1.0 - std::cos(t)) / t2;
    }
    const Matrix3d kk = mcpc::so3::hat(axis);
    const Matrix3d rodrigues = Matrix3d::Identity() + sn * kk + cs * kk * kk;
    expect_same(mcpc::so3::exp(axis), rodrigues, 4.0, "exp", k);
  }
}
