// Grasps in the simulation: a hand holds a rung or rail through a weld equality that the scene
// generator writes for every grasp phase (inactive) and that GraspManager engages and releases
// as the motion's grasp phases begin and end. This is the simulated hand's grip, not part of
// the controller: the controller only sees the F/T sensor at the wrist.
//
// Model (docs/mujoco.md, "Grasps"):
// - Engage: during a grasp phase of a limb, once its grasp site is within capture_distance of
//   the contact frame origin (the bar axis point the plan holds) and its frame within
//   capture_angle of the contact frame, the weld engages at the hand's current pose relative to
//   the bar: nothing moves at engagement (the closing fingers take the bar where it is).
// - Hold: the weld transmits force and moment, like a closed hand, up to force_limit [N] of
//   force. With a hinge grip (SceneOptions::grasp_hinge, the default) the hand turns freely
//   about the bar's axis: the grip takes force and the moments across the bar, none about it
//   (a hand closed around a 20 mm bar turns on it; the friction torque mu N r is neglected).
//   Beyond the force limit the grip slips: the weld is released for the rest of the phase and
//   a kSlipped event is recorded (a run with a slip is reported as such).
// - Release: at the end of the phase (the hand opens), whatever the load; the controller's plan
//   has the hand's wrench go to zero through the contact switch, and what is left at that
//   instant is released at once (the peak release force is recorded).
// - A grasp phase that ends without the hand reaching the bar is a kMissed event.
// - The held bar (GraspOptions::bar_geoms) collides with nothing from the engagement until,
//   after the release, the hand's geoms are clear of it: the grip is the hand's whole contact
//   with its bar. A hand whose own geoms reach into the bar it holds (a palm box closer to the
//   grasp axis than the bar's radius) otherwise pushes against its own grip: DRC-HUBO's palm
//   boxes, 18.5 mm from the axis of a 20 mm bar, loaded each grip with 370-385 N from the start.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/mujoco_robot.hpp"

namespace mcpc::sim {

struct GraspOptions {
  double capture_distance = 0.03;  ///< grasp site origin to the contact frame origin [m]
  double capture_angle = 0.5;      ///< rotation between the grasp site and contact frames [rad]
  double force_limit = 800.0;      ///< grip force beyond which the hand slips [N]
  /// Half the span of a hinge grip along the bar [m]: the two pivots of a hinge grasp
  /// (SceneOptions::grasp_hinge) sit this far either side of the grasp frame on its y axis, so
  /// the grip takes moments across the bar (a hand 0.09 m wide closed around it: the grasp
  /// points' 0.08 m of the example motions).
  double hinge_half_width = 0.04;
  /// Site on each limb's hand whose frame is the grasp frame (origin on the bar axis, y along
  /// the bar: the ContactSpec grasp convention); "" = the limb does not grasp.
  std::array<std::string, kNumStandardLimbs> grasp_sites = {"", "", "l_grasp", "r_grasp"};
  /// Per limb: a grasp with a free rotation (motion::ContactSpec::free_rotation) is captured at
  /// any rotation about the bar (capture_angle bounds the angle between the bar axes), as the
  /// controller then holds only that alignment (WholeBodyLimbFrames::free_rotation).
  std::array<bool, kNumStandardLimbs> free_rotation{};
  /// The geom of the bar of each grasp phase (a scene's SceneElement::Kind::kBar elements), set
  /// off while its grip holds (see the model above). A phase without an entry keeps its bar.
  struct Bar {
    int limb = -1;     ///< mcpc::Limb
    int phase = -1;    ///< ContactSequence phase index of the limb
    std::string geom;  ///< MJCF geom name
  };
  std::vector<Bar> bar_geoms;
  /// Throws std::invalid_argument naming the field and the value.
  void validate() const;
};

struct GraspEvent {
  enum class Kind : int { kEngaged, kReleased, kSlipped, kMissed };
  Kind kind = Kind::kEngaged;
  double time = 0.0;      ///< [s]
  int limb = -1;          ///< mcpc::Limb
  int phase = -1;         ///< ContactSequence phase index of the limb
  double force = 0.0;     ///< weld force at the event [N]
  double distance = 0.0;  ///< grasp site to contact frame origin at the event [m]
};

const char* to_string(GraspEvent::Kind kind) noexcept;

class GraspManager {
 public:
  /// Finds the weld of every grasp phase of `motion` in `robot` (grasp_weld_name) and the grasp
  /// sites. Keeps references to both (they must outlive the manager). Throws
  /// std::invalid_argument when a grasp phase has no weld or a site is missing.
  GraspManager(const motion::Motion& motion, MujocoRobot& robot, const GraspOptions& options = {});

  /// Engages, holds, slips or releases the grasps for time t [s] (the robot's state after its
  /// last advance()). noexcept; allocates nothing while fewer than the reserved events occur.
  void update(double t) noexcept;

  /// Releases every weld and clears the state and the events (after MujocoRobot::reset()).
  void reset() noexcept;

  const std::vector<GraspEvent>& events() const noexcept { return events_; }
  int count(GraspEvent::Kind kind) const noexcept;
  /// Largest weld force seen per limb [N].
  const std::array<double, kNumStandardLimbs>& peak_force() const noexcept { return peak_; }
  /// Whether limb l holds a bar now.
  bool holding(int limb) const noexcept;

 private:
  struct Phase {
    int limb = -1;
    int phase = -1;
    int weld = -1;
    double start = 0.0, end = 0.0;
    const motion::ContactSpec* contact = nullptr;
    int bar = -1;                        // its bar's geom (-1: none known)
    bool engaged = false, done = false;  // done: released, slipped or missed
    bool bar_off = false;                // the bar collides with nothing (held, or not yet clear)
  };
  void record(GraspEvent::Kind kind, double t, const Phase& p, double force,
              double distance) noexcept;

  const motion::Motion* motion_;
  MujocoRobot* robot_;
  GraspOptions options_;
  std::array<int, kNumStandardLimbs> site_{};
  std::vector<Phase> phases_;
  std::vector<GraspEvent> events_;
  std::array<double, kNumStandardLimbs> peak_{};
};

}  // namespace mcpc::sim
