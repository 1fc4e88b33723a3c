// Fitting a motion written for one robot to another one's size (docs/robots.md, "Motions on your
// robot"). The paper's motion files are written for the mcpc humanoid: CoM 0.95 m over the soles
// (reference vertical_offset), feet 0.2 m apart, 0.24 x 0.14 m soles, hand contacts where its
// arms reach. fit_motion() moves what belongs to the robot and keeps what belongs to the
// environment (stair heights and treads, ramp and board slopes, rung spacing and depth). Sideways
// and forward are the motion's own, not the world's: its stance frame has its origin on the ground
// between the feet's first contacts and its x axis along their mean heading (the soles' x axes on
// the ground), so a motion turned or moved in the world fits the same (fit(turn(m)) ==
// turn(fit(m))):
// - the reference's vertical offset moves by com_offset (the robot's CoM height minus 0.95 m);
// - foot contacts: their sideways coordinate in the stance frame scales by foot_y_scale (feet at
//   +-0.1 m become +-foot_spacing / 2); a polygon equal to the reference sole becomes the robot's
//   sole polygon; a partial one (the 75 mm toe strip on a ladder rung) keeps its size along the
//   sole's x and stays where it is in the world, against the same sole edge, the sole frame moving
//   instead; along y it spans the robot's sole as it spanned the reference one;
// - hand surface contacts (walls, supports) move up by hand_z_offset, away from the stance frame's
//   middle plane by hand_y_offset and forward along its x axis by hand_x_offset; grasps (rails,
//   rungs) by grasp_z_offset, grasp_y_offset and grasp_x_offset: a ladder's hand rungs belong to
//   the ladder its feet stand on, where a wall may move to where the robot's arms reach;
// - grasps of a limb marked in reverse_grasps are held the other way round along the bar.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "mcpc/hal/limb.hpp"

#include "mcpc/motion/motion_file.hpp"

namespace mcpc::motion {

struct MotionFit {
  double com_offset = 0.0;      ///< added to the reference rule's vertical_offset [m]
  double foot_y_scale = 1.0;    ///< foot contacts' sideways coordinate is multiplied by it [-]
  double hand_z_offset = 0.0;   ///< added to hand contacts' height [m]
  double hand_y_offset = 0.0;   ///< hand contacts move this far away from the middle plane [m]
  double hand_x_offset = 0.0;   ///< hand contacts move this far forward [m]
  double grasp_z_offset = 0.0;  ///< as hand_z_offset, for grasp contacts [m]
  double grasp_y_offset = 0.0;  ///< as hand_y_offset, for grasp contacts [m]
  double grasp_x_offset = 0.0;  ///< as hand_x_offset, for grasp contacts [m]
  /// Reference sole (centred rectangle, the motions' foot polygon) [m].
  double reference_sole_length = 0.24, reference_sole_width = 0.14;
  /// The robot's sole polygon in its sole frame, counter-clockwise; empty: foot polygons stay.
  std::vector<Eigen::Vector2d> sole;
  /// Per limb: hold every grasp of it the other way round along the bar, its contact frame
  /// turned half a turn about z (x, y -> -x, -y). A bar has no direction: the wrench model of a
  /// grasp (make_grasp_contact: points at +-width/2 along y, 3 or 4 around it, pyramids of even
  /// ridge counts) is the same under that turn, but the limb's target orientation is not, and a
  /// hand whose joint ranges reach a bar one way round may not reach it the other (mcpc-sim tries
  /// both for the hands that start on a bar: docs/robots.md, "motion_fit").
  std::array<bool, kMaxLimbs> reverse_grasps{};

  /// True when fit_motion() changes nothing.
  bool identity() const noexcept;
};

/// The motion fitted to a robot (a copy; the input is unchanged). Throws MotionFileError naming
/// the motion if the fitted sequence is invalid.
Motion fit_motion(const Motion& motion, const MotionFit& fit);

}  // namespace mcpc::motion
