// Plain-data description of one contact of a motion (paper Sec. III-B, V): a surface contact (a
// convex polygon in the contact frame, z = the surface normal pointing out of the environment
// into the limb) or a grasp contact (one frame per contact point on a rung), with its friction
// coefficient, inner margin and an optional periodic motion of the environment (Fig. 4E).
//
// This is the motion layer's own description, independent of contact/: the controller converts
// it to the wrench-distribution types (vertex positions and per-vertex frames are given here).
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <array>
#include <stdexcept>
#include <string>
#include <utility>

#include "mcpc/contact/contact.hpp"
#include "mcpc/math/pose.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc::motion {

using robot::Pose;

/// Maximum number of contact points (polygon vertices or grasp points) of one contact.
inline constexpr int kMaxContactVertices = 8;

/// The contact layer's kind (one enum for both layers): kSurface, a unilateral contact on a plane
/// (polygon vertices in the contact frame, z = 0); kGrasp, a grasp of a rung or handrail bar (one
/// frame per contact point, z = its normal).
using ContactKind = contact::ContactKind;

/// Periodic motion of the environment under a contact (Fig. 4E: floors and walls moving by
/// +-20 mm and +-2 deg). With s = sin(2 pi t / period + phase) the contact pose at time t is
/// position = nominal.position + s * translation_amplitude,
/// rotation = exp(s * rotation_amplitude) * nominal.rotation (world-frame axis-angle).
/// A zero period (the default) means a static contact.
struct PeriodicMotion {
  Vector3d translation_amplitude = Vector3d::Zero();  ///< [m], world frame
  Vector3d rotation_amplitude = Vector3d::Zero();     ///< axis-angle amplitude [rad], world frame
  double period = 0.0;                                ///< [s]; 0 = static
  double phase = 0.0;                                 ///< [rad]

  bool is_static() const noexcept { return period <= 0.0; }
};

/// What ContactSpec::validate() and the make_*_contact() functions throw: a
/// std::invalid_argument whose message names the field and the value, and field() the field
/// alone ("inner_margin", "size_y", "motion.period", "vertex_frames", ...), so that a caller that
/// built the contact from a file can point at the key the value came from.
class ContactSpecError : public std::invalid_argument {
 public:
  ContactSpecError(const std::string& what, std::string field)
      : std::invalid_argument(what), field_(std::move(field)) {}
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// One contact: where it is, what it is and how much force it can take.
struct ContactSpec {
  ContactKind kind = ContactKind::kSurface;
  /// Nominal world pose of the contact frame [m], which is also the limb end's target pose
  /// while in contact (sole or palm frame). Surface: z = outward surface normal; the polygon may
  /// cover only part of the sole (e.g. the toe strip on a ladder rung). Grasp: origin on the bar
  /// axis, y = bar axis.
  Pose pose;
  double friction = 0.6;      ///< Coulomb friction coefficient mu [-] (paper: 0.6 everywhere)
  double inner_margin = 0.0;  ///< shrink of the polygon toward its centre [m] (Fig. 3B)
  int num_vertices = 0;       ///< used entries of vertex_frames
  /// Contact points in the contact frame. Surface: rotation = identity, position = (x, y, 0),
  /// counter-clockwise seen from +z. Grasp: position on the bar surface, rotation whose z column
  /// is the point's outward normal (from the bar into the hand).
  std::array<Pose, kMaxContactVertices> vertex_frames{};
  PeriodicMotion motion;  ///< environment motion; static by default
  /// The rotation about the contact's axis of symmetry, the normal z of a surface or the bar
  /// axis y of a grasp, is the limb's to choose: the limb's IK task (in contact, on the approach
  /// and the swing to this contact) holds the other two rotations and the position only, and
  /// the robot's wrist settles the third where its posture puts it. For a palm flat on a wall or
  /// a hand round a bar, where the motion cannot know what a robot's wrist reaches (a 2-axis
  /// wrist has no such rotation to give). The wrench model keeps the contact frame as given: a
  /// surface's polygon should then fit the limb's at any rotation about the normal.
  bool free_rotation = false;

  /// World pose of the contact frame at time t [s] (the nominal pose for a static contact).
  Pose pose_at(double t) const noexcept;
  /// Linear [m/s] and angular [rad/s] velocity of the contact frame at time t, world frame.
  Vector6d velocity_at(double t) const noexcept;
  /// Centre of the contact points in the contact frame [m].
  Vector3d local_centre() const noexcept;
  /// Centre of the contact points in the world at the nominal pose [m].
  Vector3d nominal_centre() const noexcept { return pose.act(local_centre()); }
  /// Throws std::invalid_argument naming the field and the value when the contact is
  /// physically inconsistent (mu <= 0, < 1 or > kMaxContactVertices points, non-orthonormal
  /// rotation, margin < 0 or larger than the polygon, negative period, ...).
  void validate() const;
};

/// Rectangular sole or palm: size_x x size_y [m] centred at (centre_x, centre_y) of the contact
/// frame (e.g. the 75 mm toe strip of a foot on a ladder rung), four vertices counter-clockwise.
ContactSpec make_rectangle_contact(const Pose& pose, double size_x, double size_y,
                                   double friction = 0.6, double inner_margin = 0.0,
                                   double centre_x = 0.0, double centre_y = 0.0);

/// Grasp of a cylindrical bar of radius [m] along the contact frame's y axis: `points_around`
/// points (3 or 4) evenly around the bar (normal k at angle 2 pi k / points_around about y,
/// starting at +z, so the hand can push and pull), repeated at y = +-width/2 [m]: 2 x
/// points_around <= kMaxContactVertices points. Throws std::invalid_argument on bad values.
ContactSpec make_grasp_contact(const Pose& pose, double radius, double width, int points_around,
                               double friction = 0.6);

}  // namespace mcpc::motion

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/motion/detail/contact_spec_impl.hpp"
#endif
