// The constrained centroidal MPC (Sec. V-G baseline, include/mcpc/mpc/centroidal_mpc.hpp):
// the KKT conditions of every solution, checked on the condensed problem assembled from the
// MPC's own pieces and against scipy on problems built independently in Python
// (scripts/gen_mpc_fixture.py), the horizon across contact switches, allocation-free solves,
// parameter validation and the statuses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "common/alloc_counter.hpp"
#include "common/fixture_reader.hpp"
#include "contact/paper_contact_sets.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/mpc/centroidal_mpc.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::contact;

// A contact active over the intervals k0 <= k < k1.
struct TimedContact {
  Contact contact;
  int k0 = 0;
  int k1 = 0;
};

struct Problem {
  CentroidalMpcParams params;
  CentroidalPlanState initial;
  std::vector<CentroidalReference> refs;  // one per interval
  std::vector<TimedContact> contacts;
};

// The horizon of `p` into `mpc`: interval k gets the contacts active at k.
void set_horizon(CentroidalMpc& mpc, const Problem& p) {
  ContactSet set(16);
  for (int k = 0; k < p.params.horizon_steps; ++k) {
    set.clear();
    for (const TimedContact& c : p.contacts) {
      if (c.k0 <= k && k < c.k1) {
        ASSERT_TRUE(set.add(c.contact));
      }
    }
    ASSERT_TRUE(mpc.set_sample(k, set, p.refs[static_cast<std::size_t>(k)]));
  }
}

// What the guarantee of kConverged says, evaluated on the condensed problem assembled here from
// the MPC's A and b: lambda >= 0, g_j >= -tol n_j s, |g_j| <= tol n_j s on the support, and
// f <= (1 + tol) |b|^2. Returns s; also checks the reported objective.
double expect_kkt(const CentroidalMpc& mpc, double tol, const std::string& what) {
  const Eigen::MatrixXd a = mpc.condensed_matrix();
  const Eigen::VectorXd b = mpc.condensed_rhs();
  const Eigen::VectorXd x = mpc.lambda();
  const double eps = mpc.params().regularization;
  EXPECT_EQ(x.size(), a.cols()) << what;
  EXPECT_TRUE(x.allFinite()) << what;
  EXPECT_GE(x.size() == 0 ? 0.0 : x.minCoeff(), 0.0) << what;
  const Eigen::VectorXd res = a * x - b;
  const Eigen::VectorXd g = a.transpose() * res + eps * x;
  const Eigen::VectorXd n = (a.colwise().squaredNorm().transpose().array() + eps).sqrt();
  const double s = b.norm() + n.dot(x);
  double worst = 0.0;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double viol = x(j) > 0.0 ? std::abs(g(j)) : std::max(0.0, -g(j));
    worst = std::max(worst, viol / (n(j) * s));
  }
  EXPECT_LE(worst, tol) << what;
  const double f = res.squaredNorm() + eps * x.squaredNorm();
  EXPECT_LE(f, (1.0 + tol) * b.squaredNorm()) << what;
  // The reported objective is the same quantity (rounding of two evaluations of a sum of
  // 18 N + columns squares: a few hundred u relative to |b|^2 + |A| |x| terms).
  EXPECT_NEAR(mpc.result().objective, f, 1e-12 * s * s) << what;
  return s;
}

// ---- Fixture (scipy) ------------------------------------------------------------------------

Matrix3d rot9(const std::vector<double>& v, std::size_t at) {
  Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      r(i, j) = v[at + static_cast<std::size_t>(3 * i + j)];
  }
  return r;
}

Problem from_fixture(const test::FixtureCase& c) {
  Problem p;
  const int n = c.dims.at(0);
  const auto& prm = c.at("params");
  p.params.horizon_steps = n;
  p.params.horizon_dt = prm[0];
  p.params.mass = prm[1];
  p.params.inertia = Vector3d(prm[2], prm[3], prm[4]);
  p.params.q_linear_position = prm[5];
  p.params.q_linear_wrench = prm[6];
  p.params.r_linear = prm[7];
  p.params.q_angular_position = prm[8];
  p.params.q_angular_wrench = prm[9];
  p.params.r_angular = prm[10];
  p.params.regularization = prm[11];
  const auto& in = c.at("initial");
  auto v3 = [](const std::vector<double>& v, std::size_t at) {
    return Vector3d(v[at], v[at + 1], v[at + 2]);
  };
  p.initial.com = v3(in, 0);
  p.initial.com_vel = v3(in, 3);
  p.initial.com_acc = v3(in, 6);
  p.initial.euler = v3(in, 9);
  p.initial.euler_rate = v3(in, 12);
  p.initial.euler_acc = v3(in, 15);
  const auto& rc = c.at("ref_com");
  const auto& re = c.at("ref_euler");
  const auto& rw = c.at("ref_wrench");
  for (int k = 0; k < n; ++k) {
    CentroidalReference r;
    const auto k3 = static_cast<std::size_t>(3 * k);
    r.com = v3(rc, k3);
    r.euler = v3(re, k3);
    for (int a = 0; a < 6; ++a)
      r.wrench(a) = rw[static_cast<std::size_t>(6 * k + a)];
    p.refs.push_back(r);
  }
  const int count = static_cast<int>(c.at("contacts").at(0));
  for (int i = 0; i < count; ++i) {
    const auto& d = c.at("contact" + std::to_string(i));
    const int kind = static_cast<int>(d[0]);
    const int limb = static_cast<int>(d[1]);
    const double mu = d[4];
    const int ridges = static_cast<int>(d[5]);
    const Matrix3d rot = rot9(d, 6);
    const Vector3d pos = v3(d, 15);
    const int nv = static_cast<int>(d[18]);
    std::size_t at = 19;
    TimedContact tc;
    tc.k0 = static_cast<int>(d[2]);
    tc.k1 = static_cast<int>(d[3]);
    if (kind == 0) {
      SurfaceContactParams sp;
      sp.limb = limb;
      sp.friction = mu;
      sp.ridges = ridges;
      for (int j = 0; j < nv; ++j, at += 3)
        sp.vertices.push_back(v3(d, at));
      tc.contact = Contact::surface(sp);
    } else {
      GraspContactParams gp;
      gp.limb = limb;
      gp.friction = mu;
      gp.ridges = ridges;
      for (int j = 0; j < nv; ++j, at += 12) {
        GraspVertex gv;
        gv.position = v3(d, at);
        gv.rotation = rot9(d, at + 3);
        gp.vertices.push_back(gv);
      }
      tc.contact = Contact::grasp(gp);
    }
    EXPECT_TRUE(tc.contact.set_pose(rot, pos));
    p.contacts.push_back(tc);
  }
  return p;
}

// scipy's solution (nnls on the stacked system of a problem built independently) and ours: the
// KKT conditions bound how far either can be from the minimizer lambda*. For the convex f with
// half-gradient g, f(x) - f* <= 2 g^T (x - x*) <= 2 kkt s (s + s*) (nnls.hpp), and since f is
// quadratic with Hessian 2 (A^T A + eps I) and x* optimal, eps |x - x*|^2 <= f(x) - f*. So
//   |f - f_scipy| <= 2 S^2 (kkt + kkt_scipy)   and
//   |G (x - x_scipy)| <= |G|_F (sqrt(2 kkt S^2 / eps) + sqrt(2 kkt_scipy S^2 / eps))
// with S >= s + s*: 2 max(s, s_scipy) (s* lies between them to the same relative order).
// The evaluations of f themselves add a rounding of ~1e-13 S^2 (sums of squares, one ulp each).
TEST(CentroidalMpc, AgreesWithScipyOnFixtureProblems) {
  const auto cases = test::read_fixture(std::string(MCPC_SOURCE_DIR) +
                                        "/tests/fixtures/mpc/centroidal_mpc_reference.txt");
  ASSERT_GE(cases.size(), 16u);
  double worst_obj = 0.0, worst_w = 0.0, worst_kkt = 0.0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const Problem p = from_fixture(c);
    CentroidalMpc mpc(p.params);
    set_horizon(mpc, p);
    const MpcResult r = mpc.solve(p.initial, false);
    ASSERT_EQ(r.status, MpcStatus::kConverged) << to_string(r.status);
    const double s = expect_kkt(mpc, kMpcKktTolerance, c.name);
    const double f_py = c.at("objective")[0];
    const double s_py = c.at("scale")[0];
    const double kkt_py = c.at("kkt")[0];
    ASSERT_LE(kkt_py, 1e-12);  // scipy's solution is optimal to its rounding
    const double big_s = 2.0 * std::max(s, s_py);
    const double rounding = 1e-13 * big_s * big_s;
    const double obj_bound = 2.0 * big_s * big_s * (r.kkt_error + kkt_py) + rounding;
    EXPECT_LE(std::abs(r.objective - f_py), obj_bound);
    // Wrench trajectories: both G lambda about the same points m_k.
    const auto& w_py = c.at("wrench");
    const int n = p.params.horizon_steps;
    ASSERT_EQ(w_py.size(), static_cast<std::size_t>(6 * n));
    double dw2 = 0.0, g2 = 0.0, w2 = 0.0;
    for (int k = 0; k < n; ++k) {
      const Vector6d w = mpc.contact_wrench(k);
      for (int a = 0; a < 6; ++a) {
        const double d = w(a) - w_py[static_cast<std::size_t>(6 * k + a)];
        dw2 += d * d;
      }
      w2 += w.squaredNorm();
      g2 += mpc.generators(k).squaredNorm();
    }
    const double eps = p.params.regularization;
    const double lam_bound = std::sqrt(2.0 * (r.kkt_error * big_s * big_s + rounding) / eps) +
                             std::sqrt(2.0 * (kkt_py * big_s * big_s + rounding) / eps);
    EXPECT_LE(std::sqrt(dw2), std::sqrt(g2) * lam_bound);
    worst_obj = std::max(worst_obj, std::abs(r.objective - f_py) / std::max(f_py, 1e-300));
    worst_w = std::max(worst_w, std::sqrt(dw2 / std::max(w2, 1e-300)));
    worst_kkt = std::max(worst_kkt, r.kkt_error);
  }
  std::cout << "[ fixture  ] " << cases.size() << " problems: max relative objective difference "
            << worst_obj << ", max relative wrench difference " << worst_w << ", max KKT error "
            << worst_kkt << "\n";
}

// ---- Random problems ------------------------------------------------------------------------

Contact random_contact(std::mt19937& rng, int limb) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Matrix3d rot = so3::from_euler_zyx(Vector3d(0.6 * u(rng), 0.6 * u(rng), 0.6 * u(rng)));
  const Vector3d pos(0.4 * u(rng), 0.4 * u(rng), 0.75 + 0.85 * u(rng));
  const double mu = 0.7 + 0.5 * u(rng);
  const int ridges = 3 + static_cast<int>(rng() % 5);
  Contact c;
  if (rng() % 3 != 0) {
    SurfaceContactParams sp;
    sp.limb = limb;
    sp.friction = mu;
    sp.ridges = ridges;
    const double x0 = -0.02 - 0.06 * (1.0 + u(rng)), x1 = 0.02 + 0.06 * (1.0 + u(rng));
    const double y0 = -0.02 - 0.06 * (1.0 + u(rng)), y1 = 0.02 + 0.06 * (1.0 + u(rng));
    sp.vertices = scenes::rectangle(x0, x1, y0, y1);
    c = Contact::surface(sp);
  } else {
    GraspContactParams gp;
    gp.limb = limb;
    gp.friction = mu;
    gp.ridges = ridges;
    const int nv = 1 + static_cast<int>(rng() % 5);
    for (int j = 0; j < nv; ++j) {
      GraspVertex gv;
      gv.position = 0.05 * Vector3d(u(rng), u(rng), u(rng));
      gv.rotation = so3::from_euler_zyx(Vector3d(3.1 * u(rng), 1.5 * u(rng), 3.1 * u(rng)));
      gp.vertices.push_back(gv);
    }
    c = Contact::grasp(gp);
  }
  c.set_pose(rot, pos);
  return c;
}

Problem random_problem(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto log_scale = [&](double v) { return v * std::pow(10.0, 1.5 * u(rng)); };
  Problem p;
  const int n = 1 + static_cast<int>(rng() % 25);
  p.params.horizon_steps = n;
  p.params.horizon_dt = 0.2 + 0.18 * u(rng);
  p.params.mass = 70.0 + 50.0 * u(rng);
  p.params.inertia = Vector3d(10.0 + 8.0 * u(rng), 10.0 + 8.0 * u(rng), 3.0 + 2.0 * u(rng));
  p.params.q_linear_position = log_scale(2e2);
  p.params.q_linear_wrench = log_scale(5e-4);
  p.params.r_linear = log_scale(1e-8);
  p.params.q_angular_position = log_scale(1e2);
  p.params.q_angular_wrench = log_scale(5e-3);
  p.params.r_angular = log_scale(1e-8);
  p.params.regularization = log_scale(1e-9);
  // References drawn at random are far outside the cones (objectives 1e2-1e5 against 0.1-1 on
  // the paper's sets), where the Newton method needs up to ~250 steps (paper sets: 2-5).
  p.params.max_iterations = 1000;
  p.initial.com = Vector3d(0.2 * u(rng), 0.2 * u(rng), 0.9 + 0.2 * u(rng));
  p.initial.com_vel = 0.3 * Vector3d(u(rng), u(rng), u(rng));
  p.initial.com_acc = 0.5 * Vector3d(u(rng), u(rng), u(rng));
  p.initial.euler = 0.1 * Vector3d(u(rng), u(rng), u(rng));
  p.initial.euler_rate = 0.2 * Vector3d(u(rng), u(rng), u(rng));
  for (int k = 0; k < n; ++k) {
    CentroidalReference r;
    r.com = p.initial.com + 0.1 * Vector3d(u(rng), u(rng), u(rng));
    r.euler = 0.1 * Vector3d(u(rng), u(rng), u(rng));
    if (rng() % 2 == 0)
      r.wrench << 20 * u(rng), 20 * u(rng), 50 * u(rng), 5 * u(rng), 5 * u(rng), 5 * u(rng);
    p.refs.push_back(r);
  }
  const int count = 1 + static_cast<int>(rng() % 4);
  for (int i = 0; i < count; ++i) {
    TimedContact tc;
    tc.contact = random_contact(rng, i);
    tc.k0 = rng() % 2 == 0 ? 0 : static_cast<int>(rng() % static_cast<unsigned>(n));
    tc.k1 = rng() % 2 == 0 ? n : tc.k0 + 1 + static_cast<int>(rng() % static_cast<unsigned>(n));
    p.contacts.push_back(tc);
  }
  return p;
}

// 300 random problems (random contacts with switches inside the horizon, N from 1 to 25, weights
// over three decades), cold and then warm from a perturbed neighbour: every solve converges and
// meets the KKT conditions on the condensed problem.
TEST(CentroidalMpc, RandomProblemsMeetKkt) {
  std::mt19937 rng(32);
  double worst = 0.0;
  std::vector<int> cold_steps, warm_steps;
  for (int trial = 0; trial < 300; ++trial) {
    SCOPED_TRACE(trial);
    Problem p = random_problem(rng);
    CentroidalMpc mpc(p.params);
    set_horizon(mpc, p);
    MpcResult r = mpc.solve(p.initial, false);
    ASSERT_EQ(r.status, MpcStatus::kConverged) << to_string(r.status);
    expect_kkt(mpc, kMpcKktTolerance, "cold " + std::to_string(trial));
    worst = std::max(worst, r.kkt_error);
    cold_steps.push_back(r.iterations);
    // The next update: the references moved by 1 cm, the state by a little.
    for (CentroidalReference& ref : p.refs)
      ref.com += Vector3d(0.01, -0.005, 0.002);
    p.initial.com_vel += Vector3d(0.02, 0.0, -0.01);
    set_horizon(mpc, p);
    r = mpc.solve(p.initial, true);
    ASSERT_TRUE(r.warm_started);
    ASSERT_EQ(r.status, MpcStatus::kConverged) << to_string(r.status);
    expect_kkt(mpc, kMpcKktTolerance, "warm " + std::to_string(trial));
    worst = std::max(worst, r.kkt_error);
    warm_steps.push_back(r.iterations);
  }
  std::sort(cold_steps.begin(), cold_steps.end());
  std::sort(warm_steps.begin(), warm_steps.end());
  std::cout << "[ random   ] 600 solves: max KKT error " << worst
            << "; Newton steps median / p90 / max: cold " << cold_steps[150] << " / "
            << cold_steps[270] << " / " << cold_steps.back() << ", warm " << warm_steps[150]
            << " / " << warm_steps[270] << " / " << warm_steps.back() << "\n";
}

// ---- The paper's contact sets ---------------------------------------------------------------

Problem ladder_problem(int n, double horizon, int hands_until) {
  const scenes::PaperScene s = scenes::scene_c();
  Problem p;
  p.params.mass = scenes::kRobotMass;
  p.params.horizon_steps = n;
  p.params.horizon_dt = horizon / n;
  p.initial.com = s.com;
  for (int k = 0; k < n; ++k) {
    CentroidalReference r;
    r.com = s.com + Vector3d(0.0, 0.0, 0.2 * (k + 1) / n);  // climbing 0.2 m
    p.refs.push_back(r);
  }
  for (int i = 0; i < s.contacts.size(); ++i) {
    TimedContact tc;
    tc.contact = s.contacts[i];
    const bool hand = s.contacts[i].kind() == ContactKind::kGrasp;
    tc.k1 = hand ? hands_until : n;
    p.contacts.push_back(tc);
  }
  return p;
}

// (A), (B), (C) at [5]'s horizon (3 s, 20 samples), a supported CoM moving 5 cm: KKT met.
TEST(CentroidalMpc, PaperContactSetsMeetKkt) {
  for (const char motion : {'A', 'B', 'C'}) {
    SCOPED_TRACE(motion);
    const scenes::PaperScene s = motion == 'A'   ? scenes::scene_a()
                                 : motion == 'B' ? scenes::scene_b()
                                                 : scenes::scene_c();
    CentroidalMpcParams params;
    params.mass = scenes::kRobotMass;
    CentroidalMpc mpc(params);
    CentroidalPlanState init;
    init.com = s.com;
    for (int k = 0; k < params.horizon_steps; ++k) {
      CentroidalReference r;
      r.com = s.com + Vector3d(0.05, 0.0, 0.0) * (k + 1) / params.horizon_steps;
      ASSERT_TRUE(mpc.set_sample(k, s.contacts, r));
    }
    const MpcResult r = mpc.solve(init, false);
    ASSERT_EQ(r.status, MpcStatus::kConverged) << to_string(r.status);
    EXPECT_EQ(r.columns, params.horizon_steps * s.contacts.num_generators());
    expect_kkt(mpc, kMpcKktTolerance, std::string(1, motion));
  }
}

// set_moment_point (the MPC planner's receding linearization, control/mpc_planner.hpp): the
// interval's generators are taken about the given point (moment_point(k) and G_k: a force-only
// generator shifted by (m_k - p) x f), the solve still meets the KKT conditions of the problem so
// built, and set_sample() forgets the point; bad points are refused and change nothing.
TEST(CentroidalMpc, MomentPointsGivenByTheCaller) {
  Problem p = ladder_problem(12, 1.8, 12);
  CentroidalMpc mpc(p.params);
  set_horizon(mpc, p);
  ASSERT_EQ(mpc.solve(p.initial, false).status, MpcStatus::kConverged);
  const Vector3d m3 = mpc.moment_point(3);
  const Eigen::MatrixXd g3 = mpc.generators(3);
  const Vector3d point = m3 + Vector3d(0.03, -0.02, 0.05);
  EXPECT_TRUE(mpc.set_moment_point(3, point));
  EXPECT_FALSE(mpc.set_moment_point(12, point));
  EXPECT_FALSE(mpc.set_moment_point(-1, point));
  EXPECT_FALSE(mpc.set_moment_point(4, Vector3d(std::nan(""), 0.0, 0.0)));
  EXPECT_FALSE(mpc.set_moment_point(4, Vector3d(1e300, 0.0, 0.0)));
  ASSERT_EQ(mpc.solve(p.initial, false).status, MpcStatus::kConverged);
  EXPECT_EQ(mpc.moment_point(3), point);
  EXPECT_EQ(mpc.moment_point(4), 0.5 * (p.refs[3].com + p.refs[4].com));  // the default
  const Eigen::MatrixXd g = mpc.generators(3);
  ASSERT_EQ(g.cols(), g3.cols());
  for (Eigen::Index j = 0; j < g.cols(); ++j) {
    const Vector6d expected = shift_moment(g3.col(j), m3, point);
    EXPECT_LE((g.col(j) - expected).norm(), 1e-12 * (1.0 + expected.norm())) << j;
  }
  expect_kkt(mpc, kMpcKktTolerance, "moment point");
  set_horizon(mpc, p);  // set_sample forgets it
  ASSERT_EQ(mpc.solve(p.initial, false).status, MpcStatus::kConverged);
  EXPECT_EQ(mpc.moment_point(3), m3);
}

// Standing still on the ladder set: the reference (CoM at rest where it is) is feasible, so the
// unregularized optimum is the static wrench w0 = [0 0 m g 0 0 0] about the CoM in every interval
// with zero tracking cost. For any lambda0 >= 0 with G lambda0 = w0, f(lambda*) <= f(lambda0) =
// eps |lambda0|^2 and |B (w* - w0)|^2 <= f(lambda*), while B^T B >= q_w I (the wrench rows): so
// |w* - w0| <= |lambda0| sqrt(eps / min q_w) over the horizon. lambda0: the NNLS distribution of
// w0 on the set, repeated in every interval.
TEST(CentroidalMpc, StandingStillIsTheStaticWrench) {
  const scenes::PaperScene s = scenes::scene_c();
  CentroidalMpcParams params;
  params.mass = scenes::kRobotMass;
  CentroidalMpc mpc(params);
  CentroidalPlanState init;
  init.com = s.com;
  CentroidalReference ref;
  ref.com = s.com;
  for (int k = 0; k < params.horizon_steps; ++k)
    ASSERT_TRUE(mpc.set_sample(k, s.contacts, ref));
  const MpcResult r = mpc.solve(init, false);
  ASSERT_EQ(r.status, MpcStatus::kConverged);
  Vector6d w0 = Vector6d::Zero();
  w0(2) = params.mass * kGravity;
  NnlsSolver nnls(NnlsParams{6, 512, 0});
  const Eigen::MatrixXd g = mpc.generators(0);
  ASSERT_EQ(nnls.solve(g, w0, 0.0, false).status, NnlsStatus::kConverged);
  const Eigen::VectorXd lambda0 = nnls.x();
  const double fit = (g * lambda0 - w0).norm();
  ASSERT_LE(fit, 1e-9 * w0.norm());  // the static wrench is in the cone
  const double q_min = std::min(params.q_linear_wrench, params.q_angular_wrench);
  // The fit residual of lambda0 adds |B| fit / sqrt(q_min) at most; |B| <= |B|_F, bounded by
  // the sum of the weights' square roots times the largest row (kept in the margin factor 2).
  const double bound =
      2.0 * lambda0.norm() * std::sqrt(params.horizon_steps * params.regularization / q_min) + 1e-6;
  double dev2 = 0.0;
  for (int k = 0; k < params.horizon_steps; ++k)
    dev2 += (mpc.contact_wrench(k) - w0).squaredNorm();
  EXPECT_LE(std::sqrt(dev2), bound);
  // The plan stays where it is, to the same order: |c''| <= |dw| / m over 3 s.
  const double acc_bound = bound / params.mass;
  for (int k = 0; k < params.horizon_steps; ++k) {
    EXPECT_LE(mpc.planned(k).com_acc.norm(), acc_bound);
    EXPECT_LE((mpc.planned(k).com - s.com).norm(), 0.5 * acc_bound * 9.0);
  }
  std::cout << "[ standing ] |w - w0| over the horizon " << std::sqrt(dev2) << " N (bound " << bound
            << ")\n";
}

// Distance of w to the cone of G (NNLS, unregularized).
double cone_distance(const Eigen::MatrixXd& g, const Vector6d& w) {
  NnlsSolver nnls(NnlsParams{6, 1024, 0});
  nnls.solve(g, w, 0.0, false);
  return (g * nnls.x() - w).norm();
}

// The ladder with both hands released after interval 10 of 20: the intervals before use the
// grasps (their wrench is outside the cone of the toes alone), those after have only the toes'
// columns and their wrench is in the toes' cone: the horizon follows the contact sequence.
TEST(CentroidalMpc, HorizonFollowsContactSwitches) {
  const int n = 20, release = 10;
  const Problem p = ladder_problem(n, 3.0, release);
  CentroidalMpc mpc(p.params);
  set_horizon(mpc, p);
  const MpcResult r = mpc.solve(p.initial, false);
  ASSERT_EQ(r.status, MpcStatus::kConverged);
  expect_kkt(mpc, kMpcKktTolerance, "release");
  const scenes::PaperScene s = scenes::scene_c();
  ContactSet toes(4);
  int toe_columns = 0;
  for (int i = 0; i < s.contacts.size(); ++i) {
    if (s.contacts[i].kind() == ContactKind::kSurface) {
      toes.add(s.contacts[i]);
      toe_columns += s.contacts[i].num_generators();
    }
  }
  EXPECT_EQ(r.columns, release * s.contacts.num_generators() + (n - release) * toe_columns);
  for (int k = 0; k < n; ++k) {
    SCOPED_TRACE(k);
    const Vector6d w = mpc.contact_wrench(k);
    Eigen::MatrixXd g(6, toe_columns);
    int col = 0;
    for (int i = 0; i < toes.size(); ++i) {
      toes[i].world_generators(mpc.moment_point(k), g.block(0, col, 6, toes[i].num_generators()));
      col += toes[i].num_generators();
    }
    if (k < release) {
      EXPECT_EQ(mpc.lambda(k).size(), s.contacts.num_generators());
      // Hands pull: the CoM is 0.3 m behind the toes, which alone cannot hold it.
      EXPECT_GT(cone_distance(g, w), 1.0);
    } else {
      EXPECT_EQ(mpc.lambda(k).size(), toe_columns);
      EXPECT_LE(cone_distance(g, w), 1e-9 * (1.0 + w.norm()));
    }
  }
}

// set_sample() and solve() allocate nothing, cold or warm, at N = 20 and N = 80 (ladder).
TEST(CentroidalMpc, SolveIsAllocationFree) {
  for (const int n : {20, 80}) {
    SCOPED_TRACE(n);
    Problem p = ladder_problem(n, 3.0, n / 2);
    CentroidalMpc mpc(p.params);
    ContactSet full(8), toes(8);
    for (const TimedContact& c : p.contacts) {
      full.add(c.contact);
      if (c.contact.kind() == ContactKind::kSurface) toes.add(c.contact);
    }
    MpcStatus cold = MpcStatus::kInvalidInput, warm = MpcStatus::kInvalidInput;
    std::size_t count = 0;
    {
      test::AllocationScope scope;
      for (int k = 0; k < n; ++k)
        mpc.set_sample(k, k < n / 2 ? full : toes, p.refs[static_cast<std::size_t>(k)]);
      cold = mpc.solve(p.initial, false).status;
      p.initial.com_vel.x() = 0.05;
      warm = mpc.solve(p.initial, true).status;
      count = scope.count();
    }
    EXPECT_EQ(count, 0u);
    EXPECT_EQ(cold, MpcStatus::kConverged);
    EXPECT_EQ(warm, MpcStatus::kConverged);
  }
}

// An iteration cap that stops the Newton method early is reported as such, with a feasible
// lambda and a KKT error above the tolerance; without the cap the same problem converges.
TEST(CentroidalMpc, IterationCapIsReported) {
  const Problem p = ladder_problem(20, 3.0, 10);
  CentroidalMpcParams capped = p.params;
  capped.max_iterations = 1;
  CentroidalMpc mpc(capped);
  set_horizon(mpc, p);
  const MpcResult r = mpc.solve(p.initial, false);
  EXPECT_EQ(r.status, MpcStatus::kIterationLimit) << to_string(r.status);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_GT(r.kkt_error, kMpcKktTolerance);
  EXPECT_TRUE(mpc.lambda().allFinite());
  EXPECT_GE(mpc.lambda().minCoeff(), 0.0);
  CentroidalMpc full(p.params);
  set_horizon(full, p);
  const MpcResult rf = full.solve(p.initial, false);
  EXPECT_EQ(rf.status, MpcStatus::kConverged);
  EXPECT_GT(rf.iterations, 1);
}

// Unset, non-finite and oversized inputs: never kConverged, zero wrench, the plan held.
TEST(CentroidalMpc, InvalidInputIsRefused) {
  Problem p = ladder_problem(5, 1.0, 5);
  CentroidalMpc mpc(p.params);
  EXPECT_EQ(mpc.solve(p.initial).status, MpcStatus::kInvalidInput);  // nothing set
  set_horizon(mpc, p);
  ASSERT_EQ(mpc.solve(p.initial).status, MpcStatus::kConverged);
  CentroidalReference bad = p.refs[2];
  bad.com.x() = std::numeric_limits<double>::quiet_NaN();
  ContactSet set(8);
  for (const TimedContact& c : p.contacts)
    set.add(c.contact);
  EXPECT_FALSE(mpc.set_sample(2, set, bad));
  EXPECT_FALSE(mpc.set_sample(5, set, p.refs[0]));  // k outside [0, N)
  EXPECT_FALSE(mpc.set_sample(-1, set, p.refs[0]));
  MpcResult r = mpc.solve(p.initial);
  EXPECT_EQ(r.status, MpcStatus::kInvalidInput);
  EXPECT_TRUE(mpc.lambda().isZero(0.0));
  EXPECT_EQ(mpc.contact_wrench(0), Vector6d::Zero());
  EXPECT_EQ(mpc.planned(4).com, p.initial.com);
  ASSERT_TRUE(mpc.set_sample(2, set, p.refs[2]));
  EXPECT_EQ(mpc.solve(p.initial).status, MpcStatus::kConverged);
  CentroidalPlanState nan_state = p.initial;
  nan_state.euler_rate.y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(mpc.solve(nan_state).status, MpcStatus::kInvalidInput);
  bad = p.refs[1];
  bad.wrench(3) = 1e200;  // beyond kMaxPlanMagnitude
  EXPECT_FALSE(mpc.set_sample(1, set, bad));
  EXPECT_EQ(mpc.solve(p.initial).status, MpcStatus::kInvalidInput);
  // Capacity: 96 columns into an MPC sized for 64.
  CentroidalMpcParams small = p.params;
  small.max_generators = 64;
  CentroidalMpc tight(small);
  for (int k = 0; k < 5; ++k)
    tight.set_sample(k, set, p.refs[static_cast<std::size_t>(k)]);
  EXPECT_FALSE(tight.set_sample(0, set, p.refs[0]));
  EXPECT_EQ(tight.solve(p.initial).status, MpcStatus::kCapacityExceeded);
  small.max_generators = 256;
  small.max_contacts = 3;
  CentroidalMpc few(small);
  EXPECT_FALSE(few.set_sample(0, set, p.refs[0]));  // 4 contacts
}

TEST(CentroidalMpc, StatusNames) {
  EXPECT_STREQ(to_string(MpcStatus::kConverged), "converged");
  EXPECT_STREQ(to_string(MpcStatus::kIterationLimit), "iteration limit");
  EXPECT_STREQ(to_string(MpcStatus::kInaccurate), "inaccurate");
  EXPECT_STREQ(to_string(MpcStatus::kInvalidInput), "invalid input");
  EXPECT_STREQ(to_string(MpcStatus::kCapacityExceeded), "capacity exceeded");
  EXPECT_STREQ(to_string(static_cast<MpcStatus>(97)), "unknown");
}

// Every invalid parameter is rejected with its field and value in the message.
TEST(CentroidalMpc, BadParametersNameTheField) {
  struct Bad {
    std::function<void(CentroidalMpcParams&)> set;
    std::string text;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Bad> bad = {
      {[](auto& p) { p.mass = 0.0; }, "mass = 0"},
      {[&](auto& p) { p.mass = nan; }, "mass = nan"},
      {[](auto& p) { p.inertia.y() = -1.0; }, "inertia.y = -1"},
      {[](auto& p) { p.q_linear_position = -2.0; }, "q_linear_position = -2"},
      {[](auto& p) { p.q_linear_wrench = 0.0; }, "q_linear_wrench = 0"},
      {[](auto& p) { p.r_linear = -1.0; }, "r_linear = -1"},
      {[](auto& p) { p.q_angular_position = -1.0; }, "q_angular_position = -1"},
      {[](auto& p) { p.q_angular_wrench = 0.0; }, "q_angular_wrench = 0"},
      {[](auto& p) { p.r_angular = std::numeric_limits<double>::infinity(); }, "r_angular = inf"},
      {[](auto& p) { p.regularization = 0.0; }, "regularization = 0"},
      {[](auto& p) { p.horizon_dt = -0.1; }, "horizon_dt = -0.1"},
      {[](auto& p) { p.horizon_steps = 0; }, "horizon_steps = 0"},
      {[](auto& p) { p.horizon_steps = 251; }, "horizon_steps = 251"},
      {[](auto& p) { p.max_contacts = 0; }, "max_contacts = 0"},
      {[](auto& p) { p.max_contacts = 65; }, "max_contacts = 65"},
      {[](auto& p) { p.max_generators = 0; }, "max_generators = 0"},
      {[](auto& p) {
         p.horizon_steps = 250;
         p.max_generators = 2000;
       },
       "max_generators = 2000"},
      {[](auto& p) { p.max_iterations = 0; }, "max_iterations = 0"},
  };
  for (const Bad& b : bad) {
    CentroidalMpcParams p;
    b.set(p);
    try {
      CentroidalMpc mpc(p);
      ADD_FAILURE() << "accepted: " << b.text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("CentroidalMpcParams." + b.text), std::string::npos)
          << e.what();
    }
  }
  EXPECT_NO_THROW(CentroidalMpc(CentroidalMpcParams{}));
  const CentroidalMpcParams from = CentroidalMpcParams::from_planner(CentroidalPlannerParams{});
  EXPECT_EQ(from.q_linear_wrench, CentroidalPlannerParams{}.q_linear_wrench);
  EXPECT_EQ(from.inertia, CentroidalPlannerParams{}.inertia);
}

}  // namespace
