// Truthful ContactWrenchSolver (issue 11 item 1) on degenerate contact sets: collinear vertices,
// single-vertex contacts, mu = 0 .. 1e-4, opposing grasp pyramids on one point, contacts 1 km and
// 100 km from the origin with the moment point at the origin or at the CoM, weights over 4 and 12
// decades, the footnote-1 penalty, regularization 0 .. 1e-3. Every solve must meet the KKT
// conditions of the problem it assembles to kNnlsKktTolerance and agree with scipy on the same
// problem (tests/fixtures/contact/wrench_families.txt, written by scripts/gen_nnls_families.py,
// which builds the generators the way include/mcpc/contact/detail/contact_impl.hpp does).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "common/keep_max.hpp"
#include "mcpc/contact/wrench_distribution.hpp"
#include "nnls_kkt.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::contact;
using mcpc::test::evaluate_kkt;
using mcpc::test::KktReport;
using ld = long double;

struct Case {
  std::string name;
  double regularization = 0.0;
  Vector6d weight, penalty, wrench;
  Vector3d point;
  ContactSet contacts{8};
  int rows = 0, cols = 0;
  double kkt_ref = 0.0;
  Eigen::VectorXd lambda_ref;
  Vector6d resultant_ref;
};

Matrix3d read_rotation(std::istream& in) {
  Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      in >> r(i, j);
  return r;
}

std::vector<Case> load() {
  std::ifstream in(std::string(MCPC_SOURCE_DIR) + "/tests/fixtures/contact/wrench_families.txt");
  std::vector<Case> out;
  if (!in) return out;
  std::string line;
  std::getline(in, line);
  int count = 0;
  in >> count;
  for (int c = 0; c < count && in; ++c) {
    Case k;
    int nc = 0;
    in >> k.name >> nc >> k.regularization;
    for (int i = 0; i < 6; ++i)
      in >> k.weight(i);
    for (int i = 0; i < 6; ++i)
      in >> k.penalty(i);
    for (int i = 0; i < 6; ++i)
      in >> k.wrench(i);
    for (int i = 0; i < 3; ++i)
      in >> k.point(i);
    for (int i = 0; i < nc; ++i) {
      int kind = 0, nv = 0, ridges = 0;
      double mu = 0.0;
      in >> kind >> nv >> mu >> ridges;
      const Matrix3d rot = read_rotation(in);
      Vector3d pos;
      in >> pos(0) >> pos(1) >> pos(2);
      ContactCapacity cap;
      cap.max_vertices = kMaxContactVertices;
      cap.max_ridges = kMaxRidgesPerVertex;
      Contact contact;
      if (kind == 0) {
        SurfaceContactParams p;
        p.limb = i;
        p.friction = mu;
        p.ridges = ridges;
        p.capacity = cap;
        for (int v = 0; v < nv; ++v) {
          Vector3d q;
          in >> q(0) >> q(1) >> q(2);
          p.vertices.push_back(q);
        }
        contact = Contact::surface(p);
      } else {
        GraspContactParams p;
        p.limb = i;
        p.friction = mu;
        p.ridges = ridges;
        p.capacity = cap;
        for (int v = 0; v < nv; ++v) {
          GraspVertex gv;
          in >> gv.position(0) >> gv.position(1) >> gv.position(2);
          gv.rotation = read_rotation(in);
          p.vertices.push_back(gv);
        }
        contact = Contact::grasp(p);
      }
      contact.set_pose(rot, pos);
      k.contacts.add(contact);
    }
    in >> k.rows >> k.cols >> k.kkt_ref;
    k.lambda_ref.resize(k.cols);
    for (int j = 0; j < k.cols; ++j)
      in >> k.lambda_ref(j);
    for (int i = 0; i < 6; ++i)
      in >> k.resultant_ref(i);
    if (!in) break;
    out.push_back(std::move(k));
  }
  return out;
}

TEST(WrenchFamilies, DegenerateContactSetsMeetKktAndAgreeWithScipy) {
  const std::vector<Case> cases = load();
  ASSERT_EQ(cases.size(), 60u) << "fixture missing or truncated";
  double worst_kkt = 0.0, worst_resultant = 0.0, worst_objective = 0.0;
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    ContactWrenchSolverParams params;
    params.regularization = k.regularization;
    params.wrench_weight = k.weight;
    params.local_penalty = k.penalty;
    ContactWrenchSolver solver(params);
    for (int pass = 0; pass < 2; ++pass) {  // cold, then warm on the same layout
      const WrenchResult& sol = solver.solve(k.contacts, k.wrench, k.point);
      ASSERT_EQ(sol.status, WrenchStatus::kConverged) << "pass " << pass;
      EXPECT_LE(sol.kkt_error, kNnlsKktTolerance);
      const Eigen::MatrixXd a = solver.last_matrix();
      const Eigen::VectorXd b = solver.last_rhs();
      ASSERT_EQ(a.rows(), k.rows);
      ASSERT_EQ(a.cols(), k.cols);
      // The library assembles the problem scipy solved: the reference is optimal on it too (a
      // rounding-level difference of the matrices moves its KKT error by ~1e-16).
      const KktReport ref = evaluate_kkt(a, b, k.regularization, k.lambda_ref);
      ASSERT_LE(ref.kkt, 1e-12L) << "assembled problem differs from scripts/gen_nnls_families.py";
      const Eigen::VectorXd lambda = sol.lambda.head(sol.num_columns);
      const KktReport mine = evaluate_kkt(a, b, k.regularization, lambda);
      ASSERT_LE(mine.kkt, kNnlsKktTolerance) << "pass " << pass;
      // Bounds of nnls_kkt.hpp between two points with known KKT errors.
      const ld ss = mine.scale + ref.scale;
      const ld slack = 1e-16L * ss * ss;
      const ld df = mine.objective - ref.objective;
      EXPECT_LE(df, 2.0L * mine.kkt * mine.scale * ss + slack);
      EXPECT_LE(-df, 2.0L * ref.kkt * ref.scale * ss + slack);
      // The weighted resultant error is part of |A (lambda - lambda_ref)|.
      const ld d2 = 2.0L * (mine.kkt * mine.scale + ref.kkt * ref.scale) * ss + slack;
      const Vector6d dw = (sol.resultant - k.resultant_ref).cwiseProduct(k.weight.cwiseSqrt());
      EXPECT_LE(static_cast<ld>(dw.norm()), std::sqrt(d2) + 1e-15L * ss);
      mcpc::test::keep_max(worst_kkt, static_cast<double>(mine.kkt));
      mcpc::test::keep_max(worst_resultant, dw.norm() / static_cast<double>(ss));
      mcpc::test::keep_max(worst_objective, static_cast<double>(std::abs(df) / (ss * ss)));
    }
  }
  std::printf(
      "[ wrench families ] %zu cases: worst KKT error %.2e; vs scipy: |dw|_W / (s + s') <= %.2e, "
      "|df| / (s + s')^2 <= %.2e\n",
      cases.size(), worst_kkt, worst_resultant, worst_objective);
}

TEST(WrenchFamilies, CapacityBeyondTheNnlsLimitsNamesTheField) {
  ContactWrenchSolverParams p;
  p.max_generators = kNnlsMaxColsLimit + 1;
  try {
    ContactWrenchSolver s(p);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ContactWrenchSolverParams.max_generators"),
              std::string::npos)
        << e.what();
  }
  p = ContactWrenchSolverParams{};
  p.local_penalty.setConstant(1e-2);  // 6 penalty rows per contact: rows reach the NNLS limit
  p.max_contacts = (kNnlsMaxRowsLimit - 6) / 6;  // within kMaxContacts (64)
  EXPECT_NO_THROW(ContactWrenchSolver{p});
  p.max_contacts += 1;
  try {
    ContactWrenchSolver s(p);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ContactWrenchSolverParams.max_contacts"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
