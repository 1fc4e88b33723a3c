#pragma once
#include "mcpc/control/detail/timing.hpp"
#include "mcpc/control/whole_body_controller.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/config/simd.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc {

namespace detail {

// The parameters with the control period copied into the estimator and the IK.
MCPC_INLINE WholeBodyControllerParams with_period(WholeBodyControllerParams p) {
  p.validate();
  p.estimator.dt = p.controller.planner.control_dt;
  p.ik.dt = p.controller.planner.control_dt;
  p.ik.max_iterations = p.ik_max_iterations;
  p.ik.max_solves = p.ik_max_solves;
  // CoM, base orientation, and one task per limb frame (end and grasp).
  int tasks = 3;  // + the angular momentum task
  for (const WholeBodyLimbFrames& f : p.limbs)
    tasks += (f.end.empty() ? 0 : 1) + (f.grasp.empty() ? 0 : 1);
  p.ik.max_tasks = std::max(p.ik.max_tasks, tasks);
  return p;
}

[[noreturn]] MCPC_COLD MCPC_INLINE void bad_limb_frame(int limb, const char* field,
                                                       const std::string& name,
                                                       const std::string& why) {
  throw std::invalid_argument("WholeBodyControllerParams.limbs[" + std::to_string(limb) + "]." +
                              field + " = '" + name + "' " + why);
}

// The frames of the limbs against the model's link tree (any robot passes through here): every
// limb has its own end, not on another's chain; a limb's F/T frame lies between the base and its
// end (and its grasp frame); its payloads are distal to that sensor (or the sensor's own link) and
// belong to no other limb; the IMU is on the trunk, not on a limb. Throws std::invalid_argument
// naming the field and the frame.
MCPC_INLINE void check_limb_frames(const robot::RobotModel& m, const WholeBodyControllerParams& p,
                                   const std::array<int, kNumStandardLimbs>& end,
                                   const std::array<int, kNumStandardLimbs>& ft,
                                   const std::array<int, kNumStandardLimbs>& grasp, int imu) {
  auto at = [](const std::array<int, kNumStandardLimbs>& a, int l) {
    return a[static_cast<std::size_t>(l)];
  };
  auto name = [&m](int f) { return "'" + m.frame(f).name + "'"; };
  // Ends: distinct, none on the chain of another.
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    if (at(end, l) < 0) continue;
    for (int k = 0; k < l; ++k) {
      if (at(end, k) < 0) continue;
      if (at(end, k) == at(end, l)) {
        bad_limb_frame(l, "end", m.frame(at(end, l)).name,
                       "is also limbs[" + std::to_string(k) + "].end: limbs do not share ends");
      }
      if (m.frame_on_chain(at(end, k), at(end, l)) || m.frame_on_chain(at(end, l), at(end, k))) {
        bad_limb_frame(l, "end", m.frame(at(end, l)).name,
                       "and limbs[" + std::to_string(k) + "].end " + name(at(end, k)) +
                           " lie on one chain: one limb would be part of the other");
      }
    }
  }
  // The part of the tree each limb alone hangs from: up from its end while the parent link
  // carries no other limb's end and is not the root.
  std::array<int, kNumStandardLimbs> branch{};
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    int top = at(end, l);
    while (top >= 0) {
      const int parent = m.frame(top).parent;
      bool shared = parent <= 0;  // the root link (or the end is the root)
      for (int k = 0; k < kNumStandardLimbs && !shared; ++k) {
        shared = k != l && at(end, k) >= 0 && m.frame_on_chain(parent, at(end, k));
      }
      if (shared) break;
      top = parent;
    }
    branch[static_cast<std::size_t>(l)] = top;
  }
  std::vector<int> payloads;  // every limb's, to find one named twice
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const WholeBodyLimbFrames& f = p.limbs[static_cast<std::size_t>(l)];
    const int e = at(end, l), s = at(ft, l), g = at(grasp, l);
    if (s >= 0) {
      if (e >= 0 && (s == 0 || !m.frame_on_chain(s, e))) {
        bad_limb_frame(l, "ft", f.ft,
                       "is not between the base and limbs[" + std::to_string(l) + "].end " +
                           name(e) + " (a limb's F/T sensor lies on its chain; swapped limbs?)");
      }
      if (g >= 0 && !m.frame_on_chain(s, g)) {
        bad_limb_frame(l, "ft", f.ft,
                       "is not between the base and limbs[" + std::to_string(l) + "].grasp " +
                           name(g) + " (the grasp frame's wrench is what this sensor measures)");
      }
      for (int k = 0; k < l; ++k) {
        if (at(ft, k) == s) {
          bad_limb_frame(l, "ft", f.ft, "is also limbs[" + std::to_string(k) + "].ft");
        }
      }
    }
    if (g >= 0 && e >= 0 && !m.frame_on_chain(branch[static_cast<std::size_t>(l)], g)) {
      bad_limb_frame(l, "grasp", f.grasp,
                     "is not on limbs[" + std::to_string(l) + "] (below " +
                         name(branch[static_cast<std::size_t>(l)]) + ")");
    }
    for (const std::string& pname : f.payload) {
      const int pf = m.find_frame(pname);  // resolved (known) by the caller
      if (s < 0) {
        bad_limb_frame(l, "payload", pname,
                       "is given without an F/T frame (a payload is what lies beyond the sensor)");
      }
      if (!m.frame_on_chain(s, pf)) {
        bad_limb_frame(l, "payload", pname,
                       "is not distal to limbs[" + std::to_string(l) + "].ft '" + f.ft +
                           "': the sensor does not carry its weight");
      }
      if (std::find(payloads.begin(), payloads.end(), pf) != payloads.end()) {
        bad_limb_frame(l, "payload", pname, "is named twice (in this limb or another's)");
      }
      payloads.push_back(pf);
    }
  }
  // The IMU: on the trunk, not on the part of the tree a single limb hangs from.
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const int top = branch[static_cast<std::size_t>(l)];
    if (top > 0 && m.frame_on_chain(top, imu)) {  // an end on the root link hangs no branch
      throw std::invalid_argument("WholeBodyControllerParams.estimator.imu_frame = '" +
                                  p.estimator.imu_frame + "' lies on limbs[" + std::to_string(l) +
                                  "] (at or below " + name(top) + ", which only limbs[" +
                                  std::to_string(l) + "].end " + name(at(end, l)) +
                                  " hangs from): the IMU must be on the trunk");
    }
  }
}

MCPC_INLINE int resolve(const robot::RobotModel& model, const std::string& name, const char* field,
                        int limb) {
  if (name.empty()) return -1;
  const int f = model.find_frame(name);
  if (f < 0) {
    throw std::invalid_argument("WholeBodyControllerParams.limbs[" + std::to_string(limb) + "]." +
                                field + ": unknown frame '" + name + "'");
  }
  return f;
}

}  // namespace detail
using namespace detail;

MCPC_COLD MCPC_INLINE void WholeBodyControllerParams::validate() const {
  controller.validate();
  constexpr const char* kOwner = "WholeBodyControllerParams";
  param::all_non_negative(kOwner, "com_weight", com_weight);
  param::all_non_negative(kOwner, "base_orientation_weight", base_orientation_weight);
  param::all_non_negative(kOwner, "contact_weight", contact_weight);
  param::all_non_negative(kOwner, "swing_weight", swing_weight);
  param::all_non_negative(kOwner, "hand_swing_weight", hand_swing_weight);
  param::in_open(kOwner, "touchdown_force_fraction", touchdown_force_fraction, 0.0, 1.0);
  param::positive(kOwner, "activation_time_constant", activation_time_constant, "s");
  param::positive(kOwner, "grasp_placement_time_constant", grasp_placement_time_constant, "s");
  param::non_negative(kOwner, "max_grasp_placement", max_grasp_placement, "m");
  param::int_at_least(kOwner, "ik_max_solves", ik_max_solves, 1);
  param::int_at_least(kOwner, "ik_max_iterations", ik_max_iterations, 1);
  param::in_open(kOwner, "early_touchdown_force_fraction", early_touchdown_force_fraction, 0.0,
                 1.0);
  // NaN fails too; infinity turns it off.
  param::at_least_zero(kOwner, "early_touchdown_depth", early_touchdown_depth, "m");
  param::positive(kOwner, "foothold_time_constant", foothold_time_constant, "s");
  param::in_open_closed(kOwner, "anchor_min_force_fraction", anchor_min_force_fraction, 0.0, 1.0);
  param::above_zero(kOwner, "max_joint_tracking_error", max_joint_tracking_error, "rad");
  param::int_in(kOwner, "max_bridged_readings", max_bridged_readings, 0, 1000);
  param::positive(kOwner, "controller.planner.control_dt", controller.planner.control_dt, "s");
  param::all_finite(kOwner, "posture", posture, "rad");
  param::all_non_negative(kOwner, "angular_momentum_weight", angular_momentum_weight,
                          "1/(kg m^2/s)^2");
  if (controller.damping.num_limbs > kNumStandardLimbs) {
    param::fail_int(kOwner, "controller.damping.num_limbs", controller.damping.num_limbs,
                    "<= " + std::to_string(kNumStandardLimbs) +
                        " (the standard limbs the whole-body controller drives)");
  }
}

MCPC_INLINE WholeBodyController::WholeBodyController(const robot::RobotModel& model,
                                                     const HalLayout& layout,
                                                     const WholeBodyControllerParams& params)
    : model_(&model),
      layout_((layout.validate(), layout)),
      params_(with_period(params)),
      validator_(layout, params_.validator),
      estimator_(model, params_.estimator),
      kin_(model),
      controller_(params_.controller),
      ik_(model, params_.ik),
      num_limbs_(params_.controller.damping.num_limbs),
      imu_frame_(model.find_frame(params_.estimator.imu_frame)),
      q_local_(model.neutral_configuration()),
      q_cmd_(model.neutral_configuration()),
      estimator_in_{Eigen::VectorXd::Zero(model.num_joints())} {
  if (layout.num_joints != model.num_joints()) {
    throw std::invalid_argument(
        "WholeBodyController: HalLayout.num_joints = " + std::to_string(layout.num_joints) +
        " but the model '" + model.name() + "' has " + std::to_string(model.num_joints()) +
        " joints");
  }
  if (layout.num_limbs < num_limbs_) {
    throw std::invalid_argument(
        "WholeBodyController: HalLayout.num_limbs = " + std::to_string(layout.num_limbs) +
        " < controller limbs " + std::to_string(num_limbs_));
  }
  if (params_.posture.size() > 0 && params_.posture.size() != model.num_joints()) {
    param::fail_int("WholeBodyControllerParams", "posture.size()", params_.posture.size(),
                    "0 or the model's number of joints, " + std::to_string(model.num_joints()));
  }
  com_task_ = ik_.add_com_task(params_.com_weight);
  base_task_ = ik_.add_base_orientation_task(params_.base_orientation_weight);
  if ((params_.angular_momentum_weight.array() > 0.0).any()) {
    momentum_task_ = ik_.add_angular_momentum_task(params_.angular_momentum_weight,
                                                   params_.controller.planner.inertia);
  }
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const WholeBodyLimbFrames& f = params_.limbs[li];
    end_frame_[li] = resolve(model, f.end, "end", l);
    ft_frame_[li] = resolve(model, f.ft, "ft", l);
    ik_task_[li] = -1;
    if (l < num_limbs_ && end_frame_[li] < 0) {
      throw std::invalid_argument("WholeBodyControllerParams.limbs[" + std::to_string(l) +
                                  "].end is empty but the controller drives " +
                                  std::to_string(num_limbs_) + " limbs");
    }
    if (end_frame_[li] >= 0) {
      ik_task_[li] = ik_.add_frame_task(end_frame_[li], params_.swing_weight);
      ik_.set_enabled(ik_task_[li], false);
    }
    grasp_frame_[li] = l < num_limbs_ ? resolve(model, f.grasp, "grasp", l) : -1;
    grasp_task_[li] = -1;
    if (grasp_frame_[li] >= 0) {
      grasp_task_[li] = ik_.add_frame_task(grasp_frame_[li], params_.swing_weight);
      ik_.set_enabled(grasp_task_[li], false);
    }
    frame_[li] = end_frame_[li];
    payload_mass_[li] = 0.0;
    for (const std::string& name : f.payload) {
      const int pf = resolve(model, name, "payload", l);
      // A frame without mass compensates nothing: naming one is a mistake (a sole or sensor
      // frame instead of the links below the sensor), not a zero to add.
      if (!model.frame(pf).has_inertial || !(model.frame(pf).mass > 0.0)) {
        throw std::invalid_argument("WholeBodyControllerParams.limbs[" + std::to_string(l) +
                                    "].payload: frame '" + name +
                                    "' has no mass (name the links with mass below the sensor)");
      }
      payload_frames_[li].push_back(pf);
      payload_mass_[li] += model.frame(pf).mass;
    }
  }
  check_limb_frames(model, params_, end_frame_, ft_frame_, grasp_frame_, imu_frame_);
  out_.command = JointCommands(layout_);
  out_.measured_wrench.fill(Vector6d::Zero());
  out_.measured_wrench_world.fill(Vector6d::Zero());
  cin_.limbs.fill(ControllerLimbInput{});
}

MCPC_INLINE const char* WholeBodyController::check_input(
    const WholeBodyInput& input) const noexcept {
  if (input.contacts == nullptr) return "input.contacts is null";
  if (input.contacts->empty()) return "input.contacts is empty (C^d must hold a contact)";
  for (int l = 0; l < num_limbs_; ++l) {
    const WholeBodyLimbTarget& t = input.limbs[static_cast<std::size_t>(l)];
    if (!t.active) continue;
    if (!t.position.allFinite() || !t.rotation.allFinite()) {
      return "input.limbs[].position / rotation is not finite";
    }
    const double ortho = (t.rotation.transpose() * t.rotation - Matrix3d::Identity()).norm();
    if (!(ortho < 1e-6) || !(t.rotation.determinant() > 0.0)) {
      return "input.limbs[].rotation is not a rotation matrix";
    }
  }
  for (int i = 0; i < input.contacts->size(); ++i) {
    const int l = (*input.contacts)[i].limb();
    if (l < 0 || l >= num_limbs_ || !input.limbs[static_cast<std::size_t>(l)].active) {
      return "a limb of input.contacts has no active target (its contact pose)";
    }
  }
  return nullptr;
}

MCPC_INLINE const char* WholeBodyController::estimate(const SensorReadings& s,
                                                      const WholeBodyInput& input) noexcept {
  for (int j = 0; j < model_->num_joints(); ++j) {
    estimator_in_.joints(j) = s.joint_positions[static_cast<std::size_t>(j)];
  }
  q_local_.joints = estimator_in_.joints;
  kin_.update(q_local_);  // base at the origin: every pose below is in base coordinates
  const Matrix3d imu_in_base = kin_.frame_pose(imu_frame_).rotation;
  const Matrix3d r_b = s.imu.orientation.normalized().toRotationMatrix() * imu_in_base.transpose();
  const Vector3d weight_b = r_b.transpose() * Vector3d(0.0, 0.0, -kGravity);  // g in base axes

  // Measured limb wrenches: sensor frame -> limb-end frame, payload weight removed (static
  // balance of the payload: f_env + m_b g - f_s = 0 about any point; accelerations neglected).
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    if (ft_frame_[li] < 0) {
      out_.measured_wrench[li].setZero();
      out_.measured_wrench_world[li].setZero();
      continue;
    }
    const robot::Pose sensor = kin_.frame_pose(ft_frame_[li]);
    const robot::Pose end = kin_.frame_pose(frame_[li]);
    const Vector3d f_s = sensor.rotation * s.ft[li].force;
    const Vector3d n_s = sensor.rotation * s.ft[li].moment;
    Vector3d f = f_s;
    Vector3d n = n_s + (sensor.position - end.position).cross(f_s);
    if (payload_mass_[li] > 0.0) {
      Vector3d mc = Vector3d::Zero();
      for (const int pf : payload_frames_[li]) {
        const robot::Frame& fr = model_->frame(pf);
        mc += fr.mass * kin_.frame_pose(pf).act(fr.com);
      }
      const Vector3d c_b = mc / payload_mass_[li];
      const Vector3d gravity_force = payload_mass_[li] * weight_b;
      f -= gravity_force;
      n -= (c_b - end.position).cross(gravity_force);
    }
    Vector6d& local = out_.measured_wrench[li];
    local.head<3>() = end.rotation.transpose() * f;
    local.tail<3>() = end.rotation.transpose() * n;
    Vector6d& world = out_.measured_wrench_world[li];
    world.head<3>() = r_b * f;
    world.tail<3>() = r_b * n;
  }

  // Base position: every limb of C^d that has touched down votes p_b = F_i - R_b p_i^b (F_i its
  // foothold) with the weight of its measured force, so the anchor moves continuously as the load
  // shifts between limbs. A limb that has not touched yet does not vote (when none has, all vote
  // equally at their planned positions).
  // A foot out of C^d that touched down early (early_touchdown_depth) votes too, at the point
  // where it touched: when the load moves onto it before its contact phase, the support foot
  // it leaves may lift or slide.
  const contact::ContactSet& contacts = *input.contacts;
  std::array<int, kNumStandardLimbs> voter{};
  std::array<Vector3d, kNumStandardLimbs> voter_at{};
  int n = 0;
  bool any_touched = false;
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    if (contacts.find(l) != nullptr) {
      any_touched = any_touched || touched_[li];
    } else if (early_touch_[li] == EarlyTouch::kTouched) {
      any_touched = true;
    }
  }
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    if (contacts.find(l) != nullptr) {
      if (any_touched && !touched_[li]) continue;
      // The foothold moves with its contact (moving floors): p^d plus the offset of touchdown.
      voter_at[static_cast<std::size_t>(n)] =
          input.limbs[li].position + (any_touched ? foothold_[li] : Vector3d::Zero());
    } else if (early_touch_[li] == EarlyTouch::kTouched) {
      voter_at[static_cast<std::size_t>(n)] = touch_point_[li];
    } else {
      continue;
    }
    voter[static_cast<std::size_t>(n++)] = l;
  }
  double total = 0.0;
  for (int k = 0; k < n; ++k) {
    total += out_.measured_wrench[static_cast<std::size_t>(voter[static_cast<std::size_t>(k)])]
                 .head<3>()
                 .norm();
  }
  const double floor = params_.anchor_min_force_fraction * model_->total_mass() * kGravity;
  const double extra = total < floor ? (floor - total) / n : 0.0;
  Vector3d p_b = Vector3d::Zero();
  double sum = 0.0;
  int anchor = -1;
  for (int k = 0; k < n; ++k) {
    const std::size_t li = static_cast<std::size_t>(voter[static_cast<std::size_t>(k)]);
    const double w = out_.measured_wrench[li].head<3>().norm() + extra;
    const Vector3d end_b = kin_.frame_pose(frame_[li]).position;
    p_b += w * (voter_at[static_cast<std::size_t>(k)] - r_b * end_b);
    sum += w;
    if (anchor < 0) anchor = frame_[li];
  }
  p_b /= sum;
  base_position_ = p_b;
  // The estimator anchors one frame (a voter's limb end) at the position that gives the voted
  // base position.
  const Vector3d anchor_world = p_b + r_b * kin_.frame_pose(anchor).position;
  estimator_in_.imu_orientation = s.imu.orientation;
  estimator_in_.gyro = s.imu.angular_velocity;
  estimator_in_.anchor_frame = anchor;
  estimator_in_.anchor_world = anchor_world;
  const robot::StateEstimatorOutput& est = estimator_.update(estimator_in_);
  if (est.status != robot::EstimatorStatus::kOk) return "state estimator rejected the reading";
  out_.actual = est.state;
  return nullptr;
}

MCPC_INLINE void WholeBodyController::select_frames(const WholeBodyInput& input) noexcept {
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const bool grasp = input.limbs[li].active && input.limbs[li].grasp && grasp_frame_[li] >= 0;
    frame_[li] = grasp ? grasp_frame_[li] : end_frame_[li];
  }
}

MCPC_INLINE void WholeBodyController::update_footholds(const WholeBodyInput& input) noexcept {
  const double threshold = params_.touchdown_force_fraction * model_->total_mass() * kGravity;
  const robot::Configuration& q = estimator_.configuration();
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    if (input.contacts->find(l) == nullptr) {
      touched_[li] = false;
      foothold_[li].setZero();
    } else if (!touched_[li] && out_.measured_wrench[li].head<3>().norm() > threshold) {
      // Touchdown: from now on the limb is where the estimate (anchored on the other limbs) sees
      // it, not where it was planned, so the IK's world stays the real one.
      foothold_[li] = q.base_position + q.base_rotation * kin_.frame_pose(frame_[li]).position -
                      input.limbs[li].position;
      touched_[li] = true;
    } else if (!touched_[li]) {
      foothold_[li].setZero();
    }
  }
}

MCPC_INLINE bool WholeBodyController::reset(const SensorReadings& sensors,
                                            const WholeBodyInput& input, double t0,
                                            const Eigen::VectorXd& commanded_joints) noexcept {
  return reset_from(sensors, input, t0, nullptr, commanded_joints);
}

MCPC_INLINE bool WholeBodyController::reset(const SensorReadings& sensors,
                                            const WholeBodyInput& input, double t0,
                                            const CentroidalReferenceSource& references,
                                            const Eigen::VectorXd& commanded_joints) noexcept {
  return reset_from(sensors, input, t0, &references, commanded_joints);
}

MCPC_INLINE bool WholeBodyController::reset_from(const SensorReadings& sensors,
                                                 const WholeBodyInput& input, double t0,
                                                 const CentroidalReferenceSource* references,
                                                 const Eigen::VectorXd& commanded_joints) noexcept {
  initialized_ = false;
  out_.status = WholeBodyStatus::kNotInitialized;
  if (!std::isfinite(t0)) {
    out_.message = "reset(): t0 is not finite";
    return false;
  }
  if (const char* why = check_input(input)) {
    out_.message = why;
    return false;
  }
  select_frames(input);
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    foothold_[li].setZero();
    touched_[li] = l < num_limbs_ && input.contacts->find(l) != nullptr;
    ik_offset_[li].setZero();
    placement_[li].setZero();
    early_touch_[li] = EarlyTouch::kIdle;
    unloaded_time_[li] = 0.0;
    was_active_[li] = input.limbs[li].active;
    start_offset_p_[li].setZero();
    start_offset_r_[li].setZero();
  }
  // A new time base (a driver clock restarted from 0 after 0.998, or a reference lost to bad
  // stamps, must not fail the reset); the first update() may see the same reading again.
  out_.sensors = validator_.restart(sensors);
  if (!out_.sensors.ok()) {
    out_.message = out_.sensors.message();
    return false;
  }
  estimator_.reset();
  if (const char* why = estimate(sensors, input)) {
    out_.message = why;
    return false;
  }
  estimator_.reset();  // the first update() differentiates from this estimate, not from zero
  estimate(sensors, input);
  out_.actual.com_velocity.setZero();
  const bool started = references ? controller_.reset(out_.actual, *references, t0)
                                  : controller_.reset(out_.actual, t0);
  if (!started) {
    out_.message = controller_.output().message;
    return false;
  }
  controller_.warm_start(*input.contacts);  // the first update()'s solvers start warm
  q_cmd_ = estimator_.configuration();
  if (commanded_joints.size() == model_->num_joints() && commanded_joints.allFinite()) {
    q_cmd_.joints = commanded_joints;
  }
  ik_.set_posture(params_.posture.size() > 0 ? params_.posture : q_cmd_.joints);
  // The commanded limb poses before the first solve, and the IK's workspaces touched so that
  // the first update() runs warm (its IK took 2-3 times a warm cycle's time).
  ik_.warm_up(q_cmd_);
  for (int j = 0; j < model_->num_joints(); ++j) {
    out_.command.positions[static_cast<std::size_t>(j)] = q_cmd_.joints(j);
  }
  out_.command.stamp = sensors.stamp;
  out_.bridged_readings = 0;
  out_.ik = robot::IkResult{};

  out_.status = WholeBodyStatus::kOk;
  out_.message = "ok";
  initialized_ = true;
  return true;
}

MCPC_INLINE void WholeBodyController::hold(const char* why) noexcept {
  out_.status = WholeBodyStatus::kHolding;
  out_.message = why;
}

MCPC_INLINE const WholeBodyOutput& WholeBodyController::update(
    const SensorReadings& sensors, const WholeBodyInput& input,
    const CentroidalReferenceSource& references) noexcept {
  return update_with(sensors, input, &references, nullptr);
}

MCPC_INLINE const WholeBodyOutput& WholeBodyController::update(
    const SensorReadings& sensors, const WholeBodyInput& input,
    CentroidalPlanSource& plans) noexcept {
  return update_with(sensors, input, nullptr, &plans);
}

MCPC_INLINE const WholeBodyOutput& WholeBodyController::update_with(
    const SensorReadings& sensors, const WholeBodyInput& input,
    const CentroidalReferenceSource* references, CentroidalPlanSource* plans) noexcept {
  const Clock::time_point t_start = Clock::now();
  out_.times = WholeBodyStageTimes{};
  if (!initialized_) {
    out_.status = WholeBodyStatus::kNotInitialized;
    out_.message = "reset() not called";
    return out_;
  }
  if (!validation_stage(sensors, input)) {
    out_.times.total = micros(t_start, Clock::now());
    return out_;
  }
  const Clock::time_point t_valid = Clock::now();
  out_.times.validation = micros(t_start, t_valid);

  const char* degraded = nullptr;  // why the cycle is degraded, if it is
  if (!estimation_stage(sensors, input, degraded)) {
    out_.times.total = micros(t_start, Clock::now());
    return out_;
  }
  const Clock::time_point t_est = Clock::now();
  out_.times.estimation = micros(t_valid, t_est);

  const ControllerOutput& co = controller_stage(input, references, plans);
  const Clock::time_point t_ctrl = Clock::now();
  out_.times.controller = micros(t_est, t_ctrl);
  if (co.status == ControllerStatus::kInvalidInput ||
      co.status == ControllerStatus::kNotInitialized) {
    hold(co.message);
    out_.times.total = micros(t_start, Clock::now());
    return out_;
  }
  if (co.status == ControllerStatus::kDegraded && degraded == nullptr) degraded = co.message;

  ik_stage(input, co);
  const Clock::time_point t_ik = Clock::now();
  out_.times.ik = micros(t_ctrl, t_ik);
  if (out_.ik.status == robot::IkStatus::kInvalidInput) {
    hold("whole-body IK rejected its targets");
    out_.times.total = micros(t_start, t_ik);
    return out_;
  }
  send_command(sensors, degraded);
  out_.times.total = micros(t_start, Clock::now());
  return out_;
}

MCPC_ALWAYS_INLINE bool WholeBodyController::validation_stage(
    const SensorReadings& sensors, const WholeBodyInput& input) noexcept {
  if (const char* why = check_input(input)) {
    hold(why);
    return false;
  }
  select_frames(input);
  out_.sensors = validator_.check(sensors);
  return true;
}

MCPC_ALWAYS_INLINE bool WholeBodyController::estimation_stage(const SensorReadings& sensors,
                                                              const WholeBodyInput& input,
                                                              const char*& degraded) noexcept {
  // A rejected reading is bridged with the previous estimate and wrenches for a few cycles (the
  // controller keeps its clock running); after that the last command is held.
  if (out_.sensors.ok()) {
    out_.bridged_readings = 0;
    if (const char* why = estimate(sensors, input)) {
      degraded = why;
      ++out_.bridged_readings;
    } else {
      update_footholds(input);
    }
  } else {
    degraded = out_.sensors.message();  // what was rejected; the previous estimate is used
    ++out_.bridged_readings;
  }
  // Encoders against the last command: a position servo tracks within a few mrad, so a joint
  // far from its command is a frozen or failing encoder (or a blocked joint).
  if (degraded == nullptr && out_.sensors.ok()) {
    double worst = 0.0;
    for (int j = 0; j < model_->num_joints(); ++j) {
      worst = std::max(worst, std::abs(estimator_in_.joints(j) -
                                       out_.command.positions[static_cast<std::size_t>(j)]));
    }
    out_.max_joint_tracking_error = worst;
    if (worst > params_.max_joint_tracking_error) {
      degraded =
          "an encoder disagrees with its command by more than max_joint_tracking_error "
          "(frozen encoder, failing servo or blocked joint)";
    }
  }
  if (out_.bridged_readings > params_.max_bridged_readings) {
    hold(out_.sensors.ok() ? "state estimator keeps rejecting the readings"
                           : out_.sensors.message());
    return false;
  }
  return true;
}

MCPC_ALWAYS_INLINE const ControllerOutput& WholeBodyController::controller_stage(
    const WholeBodyInput& input, const CentroidalReferenceSource* references,
    CentroidalPlanSource* plans) noexcept {
  // Controller: p^d, R^d of the limbs with a target; the others keep their commanded pose so
  // their damping control stays at rest.
  cin_.actual = out_.actual;
  cin_.contacts = input.contacts;
  const robot::Kinematics& ik_kin = ik_.kinematics();
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    ControllerLimbInput& c = cin_.limbs[li];
    if (input.limbs[li].active) {
      c.desired_position = input.limbs[li].position;
      c.desired_rotation = input.limbs[li].rotation;
      if (input.limbs[li].free_rotation && params_.limbs[li].free_rotation) {
        // R^d turned about its free axis to where the commanded limb is: the damping control
        // and the IK then see no error about that axis (its task weight is 0), and the IK's
        // linearized orientation error of the two held axes stays exact for any such turn.
        const bool grasp = frame_[li] == grasp_frame_[li] && grasp_frame_[li] >= 0;
        const Vector3d axis = grasp ? Vector3d::UnitY() : Vector3d::UnitZ();
        const Eigen::Quaterniond q(c.desired_rotation.transpose() *
                                   ik_kin.frame_pose(frame_[li]).rotation);
        const double twist = 2.0 * std::atan2(q.vec().dot(axis), q.w());
        c.desired_rotation = c.desired_rotation * Eigen::AngleAxisd(twist, axis).toRotationMatrix();
      }
    } else {
      const robot::Pose p = ik_kin.frame_pose(frame_[li]);
      c.desired_position = p.position;
      c.desired_rotation = p.rotation;
    }
    c.measured_wrench = out_.measured_wrench[li];
  }
  return references != nullptr ? controller_.update(cin_, *references)
                               : controller_.update(cin_, *plans);
}

MCPC_ALWAYS_INLINE void WholeBodyController::ik_stage(const WholeBodyInput& input,
                                                      const ControllerOutput& co) noexcept {
  // The foothold blend's rate, which a held grasp's placement decays at too.
  const double blend =
      1.0 - std::exp(-params_.controller.planner.control_dt / params_.foothold_time_constant);
  blend_footholds(input, blend);
  place_grasps(input, co, blend);
  hold_early_touchdowns(input, co);
  fade_in_targets(input);
  solve_ik(input, co);
}

MCPC_ALWAYS_INLINE void WholeBodyController::blend_footholds(const WholeBodyInput& input,
                                                             double blend) noexcept {
  // IK offsets toward the footholds (first-order lag, exact discretization).
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const bool contact = input.contacts->find(l) != nullptr;
    const Vector3d goal = contact && touched_[li] ? foothold_[li] : Vector3d::Zero();
    ik_offset_[li] += blend * (goal - ik_offset_[li]);
  }
}

MCPC_ALWAYS_INLINE void WholeBodyController::place_grasps(const WholeBodyInput& input,
                                                          const ControllerOutput& co,
                                                          double blend) noexcept {
  // Grasp placement (grasp_placement_time_constant): a grasp target in the IK's world; a held
  // grasp's placement decays at the foothold blend's rate.
  const double follow = 1.0 - std::exp(-params_.controller.planner.control_dt /
                                       params_.grasp_placement_time_constant);
  const robot::Configuration& q_est = estimator_.configuration();
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const bool held = input.contacts->find(l) != nullptr && touched_[li];
    if (!input.limbs[li].active || !input.limbs[li].grasp || params_.max_grasp_placement <= 0.0) {
      placement_[li].setZero();
    } else if (held) {
      placement_[li] *= 1.0 - blend;
    } else {
      const Vector3d x = co.limbs[li].compliance_position + ik_offset_[li];
      const Vector3d d =
          q_est.base_position +
          q_est.base_rotation * (q_cmd_.base_rotation.transpose() * (x - q_cmd_.base_position)) - x;
      placement_[li] += follow * (d - placement_[li]);
      const double n = placement_[li].norm();
      if (n > params_.max_grasp_placement) placement_[li] *= params_.max_grasp_placement / n;
    }
  }
}

MCPC_ALWAYS_INLINE void WholeBodyController::hold_early_touchdowns(
    const WholeBodyInput& input, const ControllerOutput& co) noexcept {
  // Early touchdown: a foot that lands before its contact phase (a floor higher than planned)
  // would otherwise be driven on into it by position control (K_f = 0 out of contact, Table II)
  // and lift the robot off its support foot, the estimator's anchor. Its target keeps to the near
  // side of the plane of the touch; the offset that does so is where the foothold blend starts
  // when the contact phase begins, so nothing jumps.
  const double unloaded_force = params_.touchdown_force_fraction * model_->total_mass() * kGravity;
  const double robot_touch_force =
      params_.early_touchdown_force_fraction * model_->total_mass() * kGravity;
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const double touch_force =
        std::max(robot_touch_force, kSwingLoadFactor * payload_mass_[li] * kGravity);
    const bool swing = std::isfinite(params_.early_touchdown_depth) && is_foot(l) &&
                       input.limbs[li].active && !input.limbs[li].grasp &&
                       input.contacts->find(l) == nullptr;
    const Vector3d f = out_.measured_wrench_world[li].head<3>();
    if (!swing) {
      early_touch_[li] = EarlyTouch::kIdle;
      unloaded_time_[li] = 0.0;
      continue;
    }
    const Vector3d path = co.limbs[li].compliance_position + start_offset_p_[li];
    const robot::Configuration& q = estimator_.configuration();
    // Where the foot is (the estimate), not its target, which leads it by the servo's lag.
    const Vector3d at = q.base_position + q.base_rotation * kin_.frame_pose(frame_[li]).position;
    const Vector3d normal = input.limbs[li].rotation.col(2);
    if (early_touch_[li] == EarlyTouch::kIdle) {
      // Lifted off: unloaded for kEarlyTouchArmTime, so the sole's last scuffs of the lift-off
      // are not taken for a landing.
      unloaded_time_[li] = f.norm() < unloaded_force
                               ? unloaded_time_[li] + params_.controller.planner.control_dt
                               : 0.0;
      if (unloaded_time_[li] >= kEarlyTouchArmTime) early_touch_[li] = EarlyTouch::kArmed;
    } else if (early_touch_[li] == EarlyTouch::kArmed && f.dot(normal) > touch_force) {
      // A landing supports the foot along the normal of the surface it lands on; a swing that
      // strikes an edge (Atlas's toe on a stair nosing on the way up: 2.1 kN back and 1.3 kN
      // down) is pushed sideways or down and is not taken for a landing.
      early_touch_[li] = EarlyTouch::kTouched;
      touch_point_[li] = at;
      touch_normal_[li] = normal;
    } else if (early_touch_[li] == EarlyTouch::kTouched && f.norm() < unloaded_force &&
               (at - touch_point_[li]).dot(touch_normal_[li]) > params_.early_touchdown_depth) {
      // The foot went on past what it touched, unloaded: that touch is over (it votes no more
      // at a point it left), and the next one is measured afresh.
      early_touch_[li] = EarlyTouch::kArmed;
    }
    if (early_touch_[li] == EarlyTouch::kTouched) {
      const double beyond =
          (touch_point_[li] - path).dot(touch_normal_[li]) - params_.early_touchdown_depth;
      ik_offset_[li] = std::max(0.0, beyond) * touch_normal_[li];
    }
  }
}

MCPC_ALWAYS_INLINE void WholeBodyController::fade_in_targets(const WholeBodyInput& input) noexcept {
  // Targets that appear start at the commanded limb pose (activation_time_constant).
  const robot::Kinematics& ik_kin = ik_.kinematics();
  const double fade =
      std::exp(-params_.controller.planner.control_dt / params_.activation_time_constant);
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const bool active = input.limbs[li].active;
    if (active && !was_active_[li]) {
      const robot::Pose p = ik_kin.frame_pose(frame_[li]);
      start_offset_p_[li] = p.position - input.limbs[li].position;
      start_offset_r_[li] = so3::log(p.rotation * cin_.limbs[li].desired_rotation.transpose());
    } else if (active) {
      start_offset_p_[li] *= fade;
      start_offset_r_[li] *= fade;
    } else {
      start_offset_p_[li].setZero();
      start_offset_r_[li].setZero();
    }
    was_active_[li] = active;
  }
}

MCPC_ALWAYS_INLINE void WholeBodyController::solve_ik(const WholeBodyInput& input,
                                                      const ControllerOutput& co) noexcept {
  // Whole-body IK from the previous commanded configuration.
  ik_.set_target_position(com_task_, co.desired.com);
  ik_.set_target_rotation(base_task_, co.desired.rotation);
  for (int l = 0; l < num_limbs_; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const bool grasp = frame_[li] == grasp_frame_[li] && grasp_frame_[li] >= 0;
    const int task = grasp ? grasp_task_[li] : ik_task_[li];
    const int other = grasp ? ik_task_[li] : grasp_task_[li];
    if (other >= 0) ik_.set_enabled(other, false);
    if (task < 0) continue;
    const bool active = input.limbs[li].active;
    ik_.set_enabled(task, active);
    if (!active) continue;
    const bool contact = input.contacts->find(l) != nullptr;
    Vector6d weight = contact      ? params_.contact_weight
                      : is_hand(l) ? params_.hand_swing_weight
                                   : params_.swing_weight;
    // A free rotation (WholeBodyLimbTarget::free_rotation): about the bar (the grasp frame's y)
    // or the surface normal (z).
    if (input.limbs[li].free_rotation && params_.limbs[li].free_rotation) {
      weight(grasp ? 4 : 5) = 0.0;
    }
    ik_.set_weight(task, weight);
    robot::Pose target;
    // In contact the compliance displacement is applied at the foothold, where the limb is.
    target.position =
        co.limbs[li].compliance_position + ik_offset_[li] + start_offset_p_[li] - placement_[li];
    target.rotation = so3::exp(start_offset_r_[li]) * co.limbs[li].compliance_rotation;
    ik_.set_target(task, target);
  }
  out_.ik = ik_.solve(q_cmd_);
}

MCPC_ALWAYS_INLINE void WholeBodyController::send_command(const SensorReadings& sensors,
                                                          const char* degraded) noexcept {
  if (out_.ik.status != robot::IkStatus::kConverged && degraded == nullptr) {
    degraded = out_.ik.status == robot::IkStatus::kUnreachable
                   ? "whole-body IK: a target is out of reach (least-squares compromise sent)"
                   : "whole-body IK: iteration limit (last iterate sent)";
  }
  for (int j = 0; j < model_->num_joints(); ++j) {
    out_.command.positions[static_cast<std::size_t>(j)] = q_cmd_.joints(j);
  }
  // The reading's stamp when the validator accepted it; otherwise (NaN, not increasing, a gap,
  // a layout mismatch) the controller's own clock: one period after the last command.
  out_.command.stamp = stamp_accepted(out_.sensors.fault)
                           ? sensors.stamp
                           : out_.command.stamp + params_.controller.planner.control_dt;
  out_.status = degraded != nullptr ? WholeBodyStatus::kDegraded : WholeBodyStatus::kOk;
  out_.message = degraded != nullptr ? degraded : "ok";
}

}  // namespace mcpc
