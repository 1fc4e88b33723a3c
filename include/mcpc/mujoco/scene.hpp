// MuJoCo scenes generated from a motion: the robot-only MJCF embedded, plus an environment built
// from the motion's contacts, so the contacts the controller plans with and the surfaces the robot
// meets cannot drift apart.
//
// Rules (every surface contact, static or moving, of any limb; grasps of any limb):
// - Support: a surface contact whose normal points up (n_z >= up_normal_cos, e.g. soles on floors,
//   stairs, ramps, hands on a table) gets a box whose top face is the contact plane, covering the
//   contact polygon's bounding rectangle (contact frame) plus support_margin on each side. A side's
//   margin shrinks (bisection) until the box's top face, projected on the world xy plane, does not
//   overlap the polygon of a support contact on another plane. The box reaches down to floor_embed
//   below the floor along its own -z (tilted contacts get tilted slabs that join the floor), unless
//   the polygon of a lower support on another plane lies under it (ladder rungs): then it is a
//   slab of slab_thickness (at most half the gap).
// - Floor: a plane at the height of the lowest point of the foot supports' top faces (the lowest
//   foot contact; for a ramp its lowest corner; for a moving support the lowest point it reaches),
//   under the contacts' bounding box plus floor_extent.
// - Plate: other surface contacts (walls) get a box of wall_thickness behind the contact plane,
//   polygon rectangle plus support_margin.
// - Bar: a grasp contact gets a capsule along its contact frame's y axis through the frame origin,
//   radius = mean distance of the grasp points from that axis, bar_overhang beyond the outermost
//   points.
// - Moving contacts (PeriodicMotion) are mocap bodies whose frame is the contact frame; move them
//   with SceneAnimator.
// Environment geoms: group env_group, contype 2 / conaffinity 1 (they touch the robot's contact
// geoms, contype 1 / conaffinity 1, not each other), priority 1 with the contact's friction
// (mu, torsional_friction, rolling_friction), solref/solimp/condim from the robot MJCF's
// contact_class. The robot MJCF brings the options (timestep, cone="elliptic"). The scene adds a
// light and a camera ("mcpc_overview") looking at the motion.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "mcpc/hal/limb.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/terrain.hpp"

namespace mcpc::sim {

struct SceneOptions {
  /// Robot-only MJCF embedded in the scene (e.g. examples/models/mcpc_humanoid_robot.xml). Its
  /// relative file references (meshes, includes) resolve against the scene's asset_dir.
  std::string robot_mjcf;
  /// The robot-only MJCF as text (e.g. make_robot_mjcf()); used instead of robot_mjcf when
  /// non-empty.
  std::string robot_mjcf_text;
  double support_margin = 0.04;      ///< support / plate beyond the contact polygon [m]
  double slab_thickness = 0.05;      ///< support with another support below it [m]
  double wall_thickness = 0.03;      ///< plate behind a non-support surface contact [m]
  double floor_embed = 0.02;         ///< supports reach this far below the floor [m]
  double bar_overhang = 0.15;        ///< grasp bar beyond its outermost grasp points [m]
  double floor_extent = 3.0;         ///< floor beyond the contacts' bounding box (drawing) [m]
  double up_normal_cos = 0.7071;     ///< n_z at or above which a surface contact is a support [-]
  double torsional_friction = 0.02;  ///< [m] (the humanoid's value)
  double rolling_friction = 0.001;   ///< [m] (the humanoid's value)
  /// Default class of the robot MJCF whose solref/solimp/condim the environment takes; "" = none.
  std::string contact_class = "contact";
  int env_group = 2;  ///< MuJoCo geom group of the environment (0-5; 0-2 are drawn by default)
  /// Robot body that holds a grasped bar, per limb (mcpc::Limb order; "" = the limb never
  /// grasps): every grasp phase of such a limb gets an inactive weld equality from this body to
  /// the bar (the world, or the bar's mocap body when it moves), named grasp_weld_name(limb,
  /// phase), for the simulation to engage and release (docs/mujoco.md, "Grasps").
  std::array<std::string, kNumStandardLimbs> grasp_bodies = {"", "", "l_hand", "r_hand"};
  /// MuJoCo solref (time constant [s], damping ratio [-]) of the grasp welds.
  std::array<double, 2> grasp_solref = {0.02, 1.0};
  /// Grip model: true (default) = a hinge about the bar, two connect equalities (ball joints)
  /// named grasp_weld_name(limb, phase) and that name + kGraspHingeSuffix, placed on the bar
  /// axis either side of the grasp frame when the grasp engages: the hand holds the bar's
  /// position and the two rotations across it but turns freely about it, as a hand closed
  /// around a bar does; false = one weld (all six directions, the hand cannot turn on the bar).
  bool grasp_hinge = true;
  /// A moving surface is a dynamic body of this mass [kg] (and inertia [kg m^2] on each axis)
  /// welded with moving_solref to the mocap target SceneAnimator moves, so that it has a velocity
  /// and friction carries what stands on it (a mocap body's friction would not).
  double moving_mass = 500.0;
  std::array<double, 2> moving_solref = {0.004, 1.0};
  /// Uneven floors: the foothold supports raised, lowered and tilted at random (terrain.hpp);
  /// the motion's contacts stay as they are. Off by default.
  TerrainOptions terrain;

  /// Throws std::invalid_argument naming the field and the value.
  void validate() const;
};

/// One generated environment element.
struct SceneElement {
  enum class Kind : int { kFloor, kSupport, kSlab, kPlate, kBar };
  Kind kind = Kind::kFloor;
  std::string name;  ///< MJCF geom name
  int limb = -1;     ///< first limb / phase index using the contact (-1 for the floor)
  int phase = -1;
  bool moving = false;  ///< in a mocap body
  /// Support / slab / plate: margins actually used on the -x, +x, -y, +y sides (contact frame) [m].
  double margin[4] = {0.0, 0.0, 0.0, 0.0};
};

/// A grasp weld (or hinge: SceneOptions::grasp_hinge) written into a scene (inactive until
/// engaged).
struct SceneGraspWeld {
  int limb = -1;     ///< mcpc::Limb
  int phase = -1;    ///< index in ContactSequence::phases(limb)
  std::string name;  ///< MJCF equality name
};

/// A board of SceneOptions::terrain: foothold supports moved together by one rigid motion.
struct SceneTerrainBoard {
  /// The contacts on it, (limb, phase) of each distinct contact's first use.
  std::vector<std::array<int, 2>> contacts;
  Vector3d centre = Vector3d::Zero();  ///< nominal centre: mean of the contacts' centres [m]
  double raise = 0.0;                  ///< dz of the centre [m]
  double tilt = 0.0;                   ///< theta [rad] (signed) about `axis`
  Vector3d axis = Vector3d::UnitX();   ///< horizontal unit axis through the centre
  /// The rigid motion, world: x -> centre + raise e_z + R (x - centre), R = exp(tilt axis).
  robot::Pose transform;
  /// The nominal contact moved with its board.
  motion::ContactSpec apply(const motion::ContactSpec& nominal) const;
};

struct Scene {
  std::string xml;            ///< MJCF text (load with MujocoRobotParams::scene_xml)
  double floor_height = 0.0;  ///< [m]
  std::vector<SceneElement> elements;
  std::vector<SceneGraspWeld> grasp_welds;
  /// The boards SceneOptions::terrain moved (empty without a terrain); contacts on no board are
  /// where the motion says.
  std::vector<SceneTerrainBoard> terrain;
};

/// Name of the weld equality of grasp phase `phase` of `limb` ("mcpc_grasp_l<limb>_p<phase>").
/// With SceneOptions::grasp_hinge, the name of the first of its two connect equalities.
std::string grasp_weld_name(int limb, int phase);
/// (The second one's suffix is kGraspHingeSuffix, mcpc/mujoco/mujoco_robot.hpp.)

/// Builds the scene. Throws std::invalid_argument (bad options, an unreadable or malformed robot
/// MJCF, naming the file).
Scene make_scene(const motion::Motion& motion, const SceneOptions& options);
/// make_scene(motion, options).xml
std::string make_scene_xml(const motion::Motion& motion, const SceneOptions& options);

/// Moves the mocap bodies of a scene's moving contacts to ContactSpec::pose_at(t).
class SceneAnimator {
 public:
  /// Finds the mocap bodies make_scene() wrote for `motion` in `m` (none for a static motion).
  /// Keeps a pointer to the motion, which must outlive the animator. Throws std::invalid_argument
  /// when a moving contact has no mocap body in the model.
  SceneAnimator(const motion::Motion& motion, const mjModel* m);
  /// Sets mocap_pos / mocap_quat for time t [s]. No allocation.
  void apply(mjData* d, double t) const noexcept;
  int num_moving() const noexcept { return static_cast<int>(bodies_.size()); }
  /// Pre-step hook for MujocoRobot::set_pre_step_hook(&SceneAnimator::hook, &animator): applies
  /// the motion at d->time + clock_offset().
  static void hook(const mjModel* m, mjData* d, void* animator);
  /// apply() and also sets the welded dynamic bodies of the moving surfaces to the same pose and
  /// their velocity (after a reset: no jump when the welds take over).
  void place(mjData* d, double t, bool with_velocity = true) const noexcept;
  /// hook() holds the surfaces at their pose of `t0` for motion times before it (e.g. while the
  /// robot settles before the motion starts); -inf (the default) holds nothing.
  void set_start_time(double t0) noexcept { start_time_ = t0; }
  /// Motion time minus physics time [s] for hook() (default 0): e.g. t0 - settle when the
  /// physics runs `settle` seconds before the motion starts at t0.
  void set_clock_offset(double motion_minus_physics) noexcept {
    clock_offset_ = motion_minus_physics;
  }
  double clock_offset() const noexcept { return clock_offset_; }

 private:
  struct Moving {
    const motion::ContactSpec* contact;
    int mocap;      // mocap index
    int qpos = -1;  // free joint of the welded dynamic body (-1: none, a bare mocap surface)
    int qvel = -1;
  };
  std::vector<Moving> bodies_;
  double clock_offset_ = 0.0;
  double start_time_ = -std::numeric_limits<double>::infinity();
};

}  // namespace mcpc::sim
