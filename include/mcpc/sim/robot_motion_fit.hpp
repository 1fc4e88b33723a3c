// The fit of the paper's motion files (written for the mcpc humanoid) to a described robot
// (docs/robots.md, "motion_fit"): robot/ and motion/ are one layer, so their meeting point is here.
#pragma once

#include "mcpc/motion/motion_fit.hpp"
#include "mcpc/robot/robot_description.hpp"

namespace mcpc::sim {

/// The description's motion fit with its defaults filled in (the identity for the mcpc humanoid).
inline motion::MotionFit robot_motion_fit(const robot::DescribedRobot& r) {
  motion::MotionFit f;
  f.com_offset = r.fit_com_height() - robot::kMotionComHeight;
  f.foot_y_scale = r.fit_foot_spacing() / robot::kMotionFootSpacing;
  f.hand_z_offset = r.fit_hand_height_offset();
  f.hand_y_offset = r.description().motion_fit.hand_lateral_offset;
  f.hand_x_offset = r.description().motion_fit.hand_forward_offset;
  f.grasp_z_offset = r.fit_grasp_height_offset();
  f.grasp_y_offset = r.fit_grasp_lateral_offset();
  f.grasp_x_offset = r.fit_grasp_forward_offset();
  f.reference_sole_length = robot::kMotionSoleLength;
  f.reference_sole_width = robot::kMotionSoleWidth;
  f.sole = r.description().limbs[0].contact;
  return f;
}

}  // namespace mcpc::sim
