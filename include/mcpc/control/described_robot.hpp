// What the whole-body controller takes from a described robot (docs/robots.md): its limb frames
// and payloads, the IMU frame, the planner's mass and inertia, and the one gain rule that sizes
// what the paper sized for its 105 kg robot. Uses robot::DescribedRobot, which lives in mcpc::io
// (link it).
#pragma once

#include "mcpc/control/whole_body_controller.hpp"
#include "mcpc/robot/robot_description.hpp"

namespace mcpc {

/// The gain rule: multiplies by `s` the centroidal feedback gains K_P and K_D of eq. (11), the
/// damping control's K_d and K_s of every limb and phase (Table II; K_f is a ratio) and the
/// sensor validator's force and moment bounds (a robot of s times the mass: forces and moments in
/// proportion, the same motion per unit weight). s = 1 leaves every value as it is.
inline void scale_gains(WholeBodyControllerParams& p, double s) {
  if (s == 1.0) return;
  p.controller.feedback.kp *= s;
  p.controller.feedback.kd *= s;
  for (DampingLimbParams& g : p.controller.damping.limbs) {
    for (DampingGains* phase : {&g.contact, &g.non_contact}) {
      phase->kd *= s;
      phase->ks *= s;
    }
  }
  p.validator.max_force *= s;
  p.validator.max_moment *= s;
}

/// Fills `p` from the robot: per limb the end, F/T, payload and grasp frames (absent limbs get
/// none), the number of limbs driven (up to the last present: 2 without hands), the estimator's
/// IMU frame, the planner's mass (the model's) and inertia
/// (DescribedRobot::planner_inertia), then scale_gains(p, gain_scale()), then the description's
/// damping.foot_contact_kd when it gives one. The rest of `p` (the paper's presets, the IK, the
/// posture) is kept.
inline void apply_robot_description(const robot::DescribedRobot& r, WholeBodyControllerParams& p) {
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    WholeBodyLimbFrames& f = p.limbs[static_cast<std::size_t>(l)];
    f = WholeBodyLimbFrames{};
    if (!r.description().limbs[static_cast<std::size_t>(l)].present) continue;
    f.end = r.end_frame(l);
    f.ft = r.ft_frame(l);
    f.payload = r.payload(l);
    f.grasp = r.grasp_frame(l);
    f.free_rotation = r.description().limbs[static_cast<std::size_t>(l)].free_rotation;
  }
  // The limbs the controller drives: the standard ones up to the last the robot describes (a
  // robot without hands drives its feet only).
  int driven = 0;
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    if (r.description().limbs[static_cast<std::size_t>(l)].present) driven = l + 1;
  }
  p.controller.damping.num_limbs = driven;
  p.estimator.imu_frame = r.imu_frame();
  p.controller.planner.mass = r.model().total_mass();
  p.controller.planner.inertia = r.planner_inertia();
  scale_gains(p, r.gain_scale());
  const Vector6d& foot_kd = r.description().foot_contact_kd;
  if (foot_kd.allFinite()) {
    for (int l = 0; l < 2; ++l)
      p.controller.damping.limbs[static_cast<std::size_t>(l)].contact.kd = foot_kd;
  }
}

}  // namespace mcpc
