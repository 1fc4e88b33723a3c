// Issue 11 item 5: every Params field, set to an invalid value in turn, is refused at
// construction with a std::invalid_argument that names the field (and, for the parts of
// ControllerParams, the member it sits in). One table per parameter type; a row is the field as
// a caller writes it, the change, and the words the message must contain.
//
// Not in the tables: booleans (every value is valid), ControllerParams.planner.reuse_feedforward
// (likewise), the estimator's and the IK's dt and the IK's max_tasks inside
// WholeBodyControllerParams (the whole-body controller sets them from the control period and
// its task count; they are checked in the tables of the components themselves).
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "controller/synthetic_humanoid.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/control/controller.hpp"
#include "mcpc/control/whole_body_controller.hpp"
#include "mcpc/robot/state_estimator.hpp"
#include "mcpc/robot/whole_body_ik.hpp"
#include "robot/humanoid.hpp"

namespace mcpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

template <typename P>
struct Row {
  std::string field;                  // as the caller writes it
  std::function<void(P&)> set;        // makes it invalid
  std::vector<std::string> contains;  // what the message must say
};

// Each row: construct with the changed params, expect std::invalid_argument naming the field.
template <typename P>
void walk(const std::vector<Row<P>>& rows, const std::function<void(const P&)>& construct) {
  for (const Row<P>& row : rows) {
    SCOPED_TRACE(row.field);
    P p;
    row.set(p);
    try {
      construct(p);
      ADD_FAILURE() << row.field << ": invalid value accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      for (const std::string& word : row.contains)
        EXPECT_NE(what.find(word), std::string::npos) << "'" << word << "' missing from: " << what;
    }
  }
}

std::string idx(int i) { return "[" + std::to_string(i) + "]"; }

// ---- ControllerParams (planner, feedback, damping, projection, distribution, its own) -------

std::vector<Row<ControllerParams>> controller_rows() {
  using P = ControllerParams;
  std::vector<Row<P>> rows;
  auto planner = [&](const std::string& field, std::function<void(CentroidalPlannerParams&)> set,
                     const std::string& name) {
    rows.push_back({"planner." + field,
                    [set](P& p) { set(p.planner); },
                    {"ControllerParams.planner", "CentroidalPlannerParams", name}});
  };
  for (const double v : {0.0, -1.0, kNaN, kInf}) {
    planner(
        "mass", [v](auto& p) { p.mass = v; }, "mass");
    for (int i = 0; i < 3; ++i) {
      const std::string name = std::string("inertia.") + "xyz"[i];
      planner(
          name, [v, i](auto& p) { p.inertia(i) = v; }, name);
    }
    planner(
        "q_linear_position", [v](auto& p) { p.q_linear_position = v; }, "q_linear_position");
    planner(
        "r_linear", [v](auto& p) { p.r_linear = v; }, "r_linear");
    planner(
        "q_angular_position", [v](auto& p) { p.q_angular_position = v; }, "q_angular_position");
    planner(
        "r_angular", [v](auto& p) { p.r_angular = v; }, "r_angular");
    planner(
        "horizon_dt", [v](auto& p) { p.horizon_dt = v; }, "horizon_dt");
    planner(
        "control_dt", [v](auto& p) { p.control_dt = v; }, "control_dt");
  }
  for (const double v : {-1.0, kNaN, kInf}) {
    planner(
        "q_linear_wrench", [v](auto& p) { p.q_linear_wrench = v; }, "q_linear_wrench");
    planner(
        "q_angular_wrench", [v](auto& p) { p.q_angular_wrench = v; }, "q_angular_wrench");
  }
  planner(
      "control_dt", [](auto& p) { p.control_dt = 2.0 * p.horizon_dt; }, "control_dt");
  for (const int v : {0, -1, 100001})
    planner(
        "horizon_steps", [v](auto& p) { p.horizon_steps = v; }, "horizon_steps");
  planner(
      "dare.max_iterations", [](auto& p) { p.dare.max_iterations = 0; }, "dare.max_iterations");
  for (const double v : {0.0, 0.5, kNaN})
    planner(
        "dare.tolerance", [v](auto& p) { p.dare.tolerance = v; }, "dare.tolerance");
  // Valid one by one, but no usable gains (issue 15 item 13): the message names the fields.
  planner(
      "mass", [](auto& p) { p.mass = 1e12; }, "mass = 1e+12");
  planner(
      "r_linear", [](auto& p) { p.r_linear = 1e-300; }, "r_linear = 1e-300");

  for (int i = 0; i < 6; ++i) {
    for (const double v : {-1.0, kNaN, kInf}) {
      rows.push_back({"feedback.kp" + idx(i),
                      [i, v](P& p) { p.feedback.kp(i) = v; },
                      {"ControllerParams.feedback", "CentroidalFeedbackParams.kp" + idx(i)}});
      rows.push_back({"feedback.kd" + idx(i),
                      [i, v](P& p) { p.feedback.kd(i) = v; },
                      {"ControllerParams.feedback", "CentroidalFeedbackParams.kd" + idx(i)}});
    }
  }
  rows.push_back({"feedback.angular_damping",
                  [](P& p) { p.feedback.angular_damping = static_cast<AngularDamping>(7); },
                  {"ControllerParams.feedback", "angular_damping"}});

  for (const int v : {-1, kMaxLimbs + 1}) {
    rows.push_back({"damping.num_limbs",
                    [v](P& p) { p.damping.num_limbs = v; },
                    {"ControllerParams.damping", "DampingControlParams.num_limbs"}});
  }
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    for (const char* phase : {"contact", "non_contact"}) {
      const bool contact = std::string(phase) == "contact";
      for (int k = 0; k < 6; ++k) {
        const std::string base = "limbs" + idx(l) + "." + phase;
        auto gains = [l, contact](P& p) -> DampingGains& {
          DampingLimbParams& limb = p.damping.limbs[static_cast<std::size_t>(l)];
          return contact ? limb.contact : limb.non_contact;
        };
        const std::vector<std::string> kd = {"ControllerParams.damping",
                                             "DampingControlParams." + base + ".kd" + idx(k)};
        rows.push_back(
            {"damping." + base + ".kd" + idx(k), [=](P& p) { gains(p).kd(k) = 0.0; }, kd});
        rows.push_back(
            {"damping." + base + ".kd" + idx(k), [=](P& p) { gains(p).kd(k) = kInf; }, kd});
        rows.push_back(
            {"damping." + base + ".ks" + idx(k),
             [=](P& p) { gains(p).ks(k) = -1.0; },
             {"ControllerParams.damping", "DampingControlParams." + base + ".ks" + idx(k)}});
        rows.push_back(
            {"damping." + base + ".kf" + idx(k),
             [=](P& p) { gains(p).kf(k) = kNaN; },
             {"ControllerParams.damping", "DampingControlParams." + base + ".kf" + idx(k)}});
      }
    }
  }
  for (const double v : {0.0, -1.0, kNaN}) {
    rows.push_back({"damping.max_linear_displacement",
                    [v](P& p) { p.damping.max_linear_displacement = v; },
                    {"ControllerParams.damping", "DampingControlParams.max_linear_displacement"}});
    rows.push_back({"damping.max_angular_displacement",
                    [v](P& p) { p.damping.max_angular_displacement = v; },
                    {"ControllerParams.damping", "DampingControlParams.max_angular_displacement"}});
  }

  for (const char* member : {"projection", "distribution"}) {
    const bool proj = std::string(member) == "projection";
    auto solver = [proj](P& p) -> contact::ContactWrenchSolverParams& {
      return proj ? p.projection : p.distribution;
    };
    const std::string at = std::string("ControllerParams.") + member;
    auto add = [&](const std::string& field, std::function<void(P&)> set) {
      rows.push_back({std::string(member) + "." + field,
                      std::move(set),
                      {at, "ContactWrenchSolverParams." + field}});
    };
    for (const int v : {0, contact::kMaxContacts + 1, std::numeric_limits<int>::max()})
      add("max_contacts", [=](P& p) { solver(p).max_contacts = v; });
    // Within range, but 6 + 6 x 42 penalty rows exceed the NNLS's 256.
    add("max_contacts", [=](P& p) {
      solver(p).local_penalty.setOnes();
      solver(p).max_contacts = 42;
    });
    for (const int v : {0, contact::kMaxSolverGenerators + 1})
      add("max_generators", [=](P& p) { solver(p).max_generators = v; });
    for (const double v : {-1.0, kNaN, kInf})
      add("regularization", [=](P& p) { solver(p).regularization = v; });
    for (int k = 0; k < 6; ++k) {
      add("wrench_weight", [=](P& p) { solver(p).wrench_weight(k) = 0.0; });
      add("local_penalty", [=](P& p) { solver(p).local_penalty(k) = -1.0; });
    }
    add("max_iterations", [=](P& p) { solver(p).max_iterations = -1; });
  }

  for (int i = 0; i < 3; ++i) {
    for (const double v : {-1.0, kNaN, kInf}) {
      rows.push_back({"com_integral_gain" + idx(i),
                      [=](P& p) { p.com_integral_gain(i) = v; },
                      {"ControllerParams", "com_integral_gain" + idx(i)}});
    }
  }
  for (const double v : {-1.0, kNaN, kInf}) {
    rows.push_back({"com_integral_limit",
                    [=](P& p) { p.com_integral_limit = v; },
                    {"ControllerParams", "com_integral_limit"}});
  }
  for (const double v : {0.0, -0.1, 1.5, kNaN}) {
    rows.push_back({"max_projection_residual",
                    [=](P& p) { p.max_projection_residual = v; },
                    {"ControllerParams", "max_projection_residual"}});
  }
  for (const double v : {0.0, -0.1, kNaN}) {
    rows.push_back({"max_com_divergence",
                    [=](P& p) { p.max_com_divergence = v; },
                    {"ControllerParams", "max_com_divergence"}});
    rows.push_back({"max_attitude_divergence",
                    [=](P& p) { p.max_attitude_divergence = v; },
                    {"ControllerParams", "max_attitude_divergence"}});
  }
  return rows;
}

TEST(Params, EveryControllerParamsFieldNamesItself) {
  const std::vector<Row<ControllerParams>> rows = controller_rows();
  walk<ControllerParams>(rows, [](const ControllerParams& p) { Controller c(p); });
  // And validate() alone says the same for everything validate() can know.
  EXPECT_NO_THROW(ControllerParams{}.validate());
  EXPECT_GT(rows.size(), 300u);
}

// ---- NnlsParams --------------------------------------------------------------------------

TEST(Params, EveryNnlsParamsFieldNamesItself) {
  using contact::NnlsParams;
  std::vector<Row<NnlsParams>> rows;
  for (const int v : {0, -1, contact::kNnlsMaxRowsLimit + 1})
    rows.push_back({"max_rows", [v](NnlsParams& p) { p.max_rows = v; }, {"NnlsParams.max_rows"}});
  for (const int v : {0, -1, contact::kNnlsMaxColsLimit + 1})
    rows.push_back({"max_cols", [v](NnlsParams& p) { p.max_cols = v; }, {"NnlsParams.max_cols"}});
  rows.push_back({"max_iterations",
                  [](NnlsParams& p) { p.max_iterations = -1; },
                  {"NnlsParams.max_iterations"}});
  walk<NnlsParams>(rows, [](const NnlsParams& p) { contact::NnlsSolver s(p); });
}

// ---- WholeBodyIkParams and StateEstimatorParams -------------------------------------------

TEST(Params, EveryIkParamsFieldNamesItself) {
  using robot::WholeBodyIkParams;
  using P = WholeBodyIkParams;
  std::vector<Row<P>> rows;
  auto add = [&](const std::string& field, std::function<void(P&)> set) {
    rows.push_back({field, std::move(set), {"WholeBodyIkParams." + field + " = "}});
  };
  for (const int v : {0, -1}) {
    add("max_iterations", [v](P& p) { p.max_iterations = v; });
    add("max_limit_passes", [v](P& p) { p.max_limit_passes = v; });
    add("max_tasks", [v](P& p) { p.max_tasks = v; });
  }
  add("max_solves", [](P& p) { p.max_solves = -1; });  // 0: no bound
  // A tolerance of inf would make every solve "converged" without moving.
  for (const double v : {0.0, -1.0, kNaN, kInf}) {
    add("position_tolerance", [v](P& p) { p.position_tolerance = v; });
    add("orientation_tolerance", [v](P& p) { p.orientation_tolerance = v; });
    add("damping", [v](P& p) { p.damping = v; });
  }
  for (const double v : {-0.1, 1.5, kNaN})
    add("posture_gain", [v](P& p) { p.posture_gain = v; });
  for (const double v : {-1.0, kNaN, kInf})
    add("dt", [v](P& p) { p.dt = v; });
  for (const double v : {-0.1, 1.0, kNaN})
    add("stall_ratio", [v](P& p) { p.stall_ratio = v; });
  // Capacity: INT_MAX tasks reserved ~100 GB before failing with std::bad_alloc.
  add("max_tasks", [](P& p) { p.max_tasks = std::numeric_limits<int>::max(); });
  walk<P>(rows, [](const P& p) { robot::WholeBodyIk ik(test::humanoid(), p); });
  P most;
  most.max_tasks = robot::kMaxIkTasks;
  EXPECT_NO_THROW(robot::WholeBodyIk(test::humanoid(), most));
}

TEST(Params, EveryEstimatorParamsFieldNamesItself) {
  using P = robot::StateEstimatorParams;
  std::vector<Row<P>> rows;
  for (const double v : {0.0, -1.0, kNaN, kInf})
    rows.push_back({"dt", [v](P& p) { p.dt = v; }, {"StateEstimatorParams", "dt"}});
  for (const double v : {-1.0, kNaN, kInf}) {
    rows.push_back({"velocity_cutoff",
                    [v](P& p) { p.velocity_cutoff = v; },
                    {"StateEstimatorParams", "velocity_cutoff"}});
  }
  rows.push_back(
      {"imu_frame", [](P& p) { p.imu_frame = "no_such_frame"; }, {"imu_frame", "no_such_frame"}});
  walk<P>(rows, [](const P& p) { robot::KinematicStateEstimator e(test::humanoid(), p); });
}

// ---- WholeBodyControllerParams -------------------------------------------------------------

TEST(Params, EveryWholeBodyControllerParamsFieldNamesItself) {
  using P = WholeBodyControllerParams;
  std::vector<Row<P>> rows;
  const std::string wbc = "WholeBodyControllerParams";
  for (int i = 0; i < 3; ++i) {
    rows.push_back({"com_weight" + idx(i),
                    [i](P& p) { p.com_weight(i) = -1.0; },
                    {wbc, "com_weight", idx(i)}});
    rows.push_back({"base_orientation_weight" + idx(i),
                    [i](P& p) { p.base_orientation_weight(i) = kNaN; },
                    {wbc, "base_orientation_weight", idx(i)}});
  }
  for (int i = 0; i < 6; ++i) {
    rows.push_back({"contact_weight" + idx(i),
                    [i](P& p) { p.contact_weight(i) = -1.0; },
                    {wbc, "contact_weight", idx(i)}});
    rows.push_back({"swing_weight" + idx(i),
                    [i](P& p) { p.swing_weight(i) = kInf; },
                    {wbc, "swing_weight", idx(i)}});
    rows.push_back({"hand_swing_weight" + idx(i),
                    [i](P& p) { p.hand_swing_weight(i) = -1.0; },
                    {wbc, "hand_swing_weight", idx(i)}});
  }
  for (const double v : {0.0, 1.5, kNaN}) {
    rows.push_back({"anchor_min_force_fraction",
                    [v](P& p) { p.anchor_min_force_fraction = v; },
                    {wbc + ".anchor_min_force_fraction"}});
  }
  for (const double v : {0.0, 1.0, kNaN}) {
    rows.push_back({"touchdown_force_fraction",
                    [v](P& p) { p.touchdown_force_fraction = v; },
                    {wbc + ".touchdown_force_fraction"}});
  }
  for (const double v : {0.0, 1.0, kNaN}) {
    rows.push_back({"early_touchdown_force_fraction",
                    [v](P& p) { p.early_touchdown_force_fraction = v; },
                    {wbc + ".early_touchdown_force_fraction"}});
  }
  for (const double v : {-0.001, kNaN}) {  // infinity is allowed: off
    rows.push_back({"early_touchdown_depth",
                    [v](P& p) { p.early_touchdown_depth = v; },
                    {wbc + ".early_touchdown_depth"}});
  }
  for (const double v : {0.0, kNaN, kInf}) {
    rows.push_back({"foothold_time_constant",
                    [v](P& p) { p.foothold_time_constant = v; },
                    {wbc + ".foothold_time_constant"}});
    rows.push_back({"activation_time_constant",
                    [v](P& p) { p.activation_time_constant = v; },
                    {wbc + ".activation_time_constant"}});
    rows.push_back({"grasp_placement_time_constant",
                    [v](P& p) { p.grasp_placement_time_constant = v; },
                    {wbc + ".grasp_placement_time_constant"}});
  }
  for (const double v : {-1e-3, kNaN, kInf}) {
    rows.push_back({"max_grasp_placement",
                    [v](P& p) { p.max_grasp_placement = v; },
                    {wbc + ".max_grasp_placement"}});
  }
  for (int i = 0; i < 3; ++i) {
    for (const double v : {-1.0, kNaN, kInf}) {
      rows.push_back({"angular_momentum_weight" + idx(i),
                      [i, v](P& p) { p.angular_momentum_weight(i) = v; },
                      {wbc + ".angular_momentum_weight"}});
    }
  }
  for (const int v : {-1, 1001}) {
    rows.push_back({"max_bridged_readings",
                    [v](P& p) { p.max_bridged_readings = v; },
                    {wbc + ".max_bridged_readings"}});
  }
  for (const double v : {0.0, kNaN}) {
    rows.push_back({"max_joint_tracking_error",
                    [v](P& p) { p.max_joint_tracking_error = v; },
                    {wbc + ".max_joint_tracking_error"}});
  }
  rows.push_back(
      {"posture", [](P& p) { p.posture = Eigen::VectorXd::Constant(3, 0.0); }, {wbc + ".posture"}});
  rows.push_back({"posture",
                  [](P& p) {
                    p.posture = Eigen::VectorXd::Zero(test::humanoid().num_joints());
                    p.posture(0) = kNaN;
                  },
                  {wbc + ".posture"}});
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::string at = wbc + ".limbs" + idx(l);
    rows.push_back(
        {"limbs" + idx(l) + ".end", [l](P& p) { p.limbs[l].end = "nope"; }, {at + ".end", "nope"}});
    rows.push_back(
        {"limbs" + idx(l) + ".end", [l](P& p) { p.limbs[l].end.clear(); }, {at + ".end"}});
    rows.push_back(
        {"limbs" + idx(l) + ".ft", [l](P& p) { p.limbs[l].ft = "nope"; }, {at + ".ft", "nope"}});
    rows.push_back({"limbs" + idx(l) + ".payload",
                    [l](P& p) { p.limbs[l].payload = {"nope"}; },
                    {at + ".payload", "nope"}});
    rows.push_back({"limbs" + idx(l) + ".payload (a frame without mass)",
                    [l](P& p) { p.limbs[l].payload = {l < 2 ? "l_ankle_ft" : "l_palm"}; },
                    {at + ".payload", l < 2 ? "l_ankle_ft" : "l_palm", "no mass"}});
    rows.push_back({"limbs" + idx(l) + ".ft (empty, with payload frames)",
                    [l](P& p) { p.limbs[l].ft.clear(); },
                    {at, "payload"}});
    rows.push_back({"limbs" + idx(l) + ".grasp",
                    [l](P& p) { p.limbs[l].grasp = "nope"; },
                    {at + ".grasp", "nope"}});
  }
  // The nested parameters: the components name their fields.
  rows.push_back({"controller.planner.mass",
                  [](P& p) { p.controller.planner.mass = 0.0; },
                  {"ControllerParams.planner", "mass"}});
  rows.push_back({"controller.damping.num_limbs",
                  [](P& p) { p.controller.damping.num_limbs = 5; },
                  {"controller.damping.num_limbs"}});
  rows.push_back({"estimator.velocity_cutoff",
                  [](P& p) { p.estimator.velocity_cutoff = -1.0; },
                  {"StateEstimatorParams", "velocity_cutoff"}});
  rows.push_back(
      {"estimator.imu_frame", [](P& p) { p.estimator.imu_frame = "nope"; }, {"imu_frame", "nope"}});
  rows.push_back({"ik.damping",
                  [](P& p) { p.ik.damping = 0.0; },
                  {"WholeBodyIkParams.damping = 0: must be finite and > 0"}});
  rows.push_back({"ik.posture_gain",
                  [](P& p) { p.ik.posture_gain = 2.0; },
                  {"WholeBodyIkParams.posture_gain = 2: must be in [0, 1]"}});
  const std::string sv = "SensorValidatorParams.";
  for (const char* field :
       {"max_stamp_gap", "max_stamp_age", "max_force", "max_moment", "quaternion_norm_tolerance",
        "max_angular_velocity", "max_linear_acceleration", "attitude_tolerance"}) {
    const std::string f = field;
    rows.push_back({"validator." + f,
                    [f](P& p) {
                      SensorValidatorParams& v = p.validator;
                      double* x = f == "max_stamp_gap"               ? &v.max_stamp_gap
                                  : f == "max_stamp_age"             ? &v.max_stamp_age
                                  : f == "max_force"                 ? &v.max_force
                                  : f == "max_moment"                ? &v.max_moment
                                  : f == "quaternion_norm_tolerance" ? &v.quaternion_norm_tolerance
                                  : f == "max_angular_velocity"      ? &v.max_angular_velocity
                                  : f == "attitude_tolerance"        ? &v.attitude_tolerance
                                                                     : &v.max_linear_acceleration;
                      *x = 0.0;
                    },
                    {sv + f}});
  }
  const int joints = test::humanoid().num_joints();
  for (int j = 0; j < joints; ++j) {
    rows.push_back({"validator.joint_lower" + idx(j),
                    [j](P& p) { p.validator.joint_lower[static_cast<std::size_t>(j)] = kNaN; },
                    {sv + "joint_lower" + idx(j) + " = nan: must be finite [rad]"}});
    rows.push_back({"validator.joint_upper" + idx(j),
                    [j](P& p) { p.validator.joint_upper[static_cast<std::size_t>(j)] = -7.0; },
                    {sv + "joint_upper" + idx(j) + " = -7: must be > joint_lower" + idx(j)}});
  }
  walk<P>(rows,
          [](const P& p) { WholeBodyController c(test::humanoid(), test::humanoid_layout(), p); });
}

}  // namespace
}  // namespace mcpc
