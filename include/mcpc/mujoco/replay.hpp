// Browser replay of a full-body run (docs/viewer.md): what run_humanoid() records when
// HumanoidSimOptions::replay_rate > 0, and the writer of the self-contained folder (index.html,
// the viewer's JavaScript bundle, the geometry and the log as JavaScript files) that opens from
// disk in a browser. Not real-time code: it records into vectors, like the run's log.
#pragma once

#include "mcpc/config/abi.hpp"

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "mcpc/control/whole_body_controller.hpp"
#include "mcpc/motion/contact_sequence.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/robot_model.hpp"

struct mjModel_;
struct mjData_;

namespace mcpc::sim {

/// One drawn MuJoCo geom of the run's model, posed in the frame it moves with.
struct ReplayGeom {
  /// The mcpc body (RobotModel index) it moves with, or -1 for the environment.
  int body = -1;
  /// For the environment: the moving scene body (ReplayLog::scene_bodies index), -1 static.
  int scene_body = -1;
  std::string type;  ///< "box", "sphere", "capsule", "cylinder", "ellipsoid", "plane", "mesh"
  Vector3d size = Vector3d::Zero();  ///< MuJoCo's geom_size (half sizes, radius, half length)
  robot::Pose pose;                  ///< in the body's frame (world for static environment)
  std::array<double, 4> rgba{};
  int mesh = -1;  ///< ReplayLog::meshes index for "mesh"
};

struct ReplayMesh {
  std::vector<float> vertices;  ///< x y z per vertex, in the geom's frame [m]
  std::vector<int> faces;       ///< three vertex indices per triangle
};

/// Everything a replay shows, recorded during a run at ReplayLog::rate frames per second.
struct ReplayLog {
  double rate = 0.0;  ///< frames per second of the recording
  std::string robot;  ///< the robot description's name
  std::shared_ptr<const robot::RobotModel> model;
  std::array<int, kNumStandardLimbs> limb_frames{};  ///< limb-end frames of the model
  std::vector<ReplayGeom> geoms;
  std::vector<ReplayMesh> meshes;
  std::vector<std::string> scene_bodies;  ///< moving environment bodies (MuJoCo names)
  /// The contact sequence as it ran (fitted to the robot).
  motion::ContactSequence sequence;

  // One entry per frame (flat arrays, frame-major).
  std::vector<double> t;
  std::vector<double> base_position, base_quaternion;               ///< 3 and 4 (w x y z) per frame
  std::vector<double> joints;                                       ///< num_joints per frame
  std::vector<double> com_true, com_desired, com_planned, com_ref;  ///< 3 per frame
  std::vector<double> zmp_measured;                                 ///< 3 per frame (NaN: none)
  /// Per limb (4 per frame, 3 for vectors): limb-end position (ground truth), measured and
  /// desired force rotated into the world with the limb end's true rotation, and their normal
  /// (limb-frame z) components.
  std::vector<double> limb_position, force_measured, force_desired;
  std::vector<double> normal_measured, normal_desired;
  std::vector<unsigned> contact_mask;
  std::vector<int> status;       ///< WholeBodyStatus as int: the worst of the frame's cycles
  std::vector<double> tilt_deg;  ///< base tilt, ground truth
  /// Stage times of update() [us]: the largest total over the cycles since the previous frame,
  /// and the stages of the cycle that had it.
  std::vector<double> update_total, update_validation, update_estimation, update_controller,
      update_ik;
  std::vector<double> scene_pose;  ///< 7 (x y z w qx qy qz) per moving scene body per frame
};

/// Records a ReplayLog during run_humanoid(): construct after the loop has settled, call
/// cycle() every control cycle.
class ReplayRecorder {
 public:
  /// `rate` frames per second (> 0, at most one frame per control period `dt`).
  ReplayRecorder(std::shared_ptr<const robot::RobotModel> model,
                 const std::array<int, kNumStandardLimbs>& limb_frames,
                 const motion::ContactSequence& sequence, const mjModel_* m, const mjData_* d,
                 const robot::Configuration& q, double rate, double dt);

  /// One control cycle at time t [s]: `kin` updated at the true configuration `q`, `d` the
  /// simulation's state.
  struct Cycle {
    double t = 0.0;
    const robot::Configuration* q = nullptr;
    const robot::Kinematics* kin = nullptr;
    const mjData_* d = nullptr;
    Vector3d com_true, com_desired, com_planned, com_ref, zmp_measured;
    std::array<Vector6d, kNumStandardLimbs> measured{}, desired{};  ///< limb-end frame
    unsigned contact_mask = 0;
    WholeBodyStatus status = WholeBodyStatus::kOk;
    WholeBodyStageTimes times;
    double tilt_deg = 0.0;
  };
  void cycle(const Cycle& c);

  /// The robot's name in the replay (default: the URDF's, RobotModel::name()).
  void set_robot_name(const std::string& name) { log_->robot = name; }

  std::shared_ptr<const ReplayLog> log() const { return log_; }

 private:
  std::shared_ptr<ReplayLog> log_;
  std::vector<int> scene_body_ids_;  // MuJoCo body ids of ReplayLog::scene_bodies
  int every_ = 1, count_ = 0;
  WholeBodyStageTimes worst_;
  int worst_status_ = 0;
};

/// Where the viewer's built files (viewer.js, index.html) are: MCPC_VIEWER_DIR, else the build
/// tree's, else the installed share/mcpc/viewer. Empty when none has viewer.js.
std::string default_viewer_dir();

/// Writes the replay folder `dir` (created): index.html and viewer.js from `viewer_dir`,
/// geometry.js (the meshes and primitives), replay.js (the log, the contact phases, the
/// summary `summary_json` and `motion_name`, and the check poses: every body's pose from
/// mcpc's kinematics at `checks` frames spread over the run, for the browser test).
/// Throws std::runtime_error when a file cannot be read or written, std::invalid_argument for an
/// empty log.
void write_replay(const ReplayLog& log, const std::string& dir, const std::string& motion_name,
                  const std::string& summary_json, const std::string& viewer_dir, int checks = 6);

}  // namespace mcpc::sim
