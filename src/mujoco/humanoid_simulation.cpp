#include "mcpc/mujoco/humanoid_simulation.hpp"

#include <memory>

#include <sys/stat.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/mujoco/grasp.hpp"
#include "mcpc/mujoco/mujoco_robot.hpp"
#include "mcpc/mujoco/replay.hpp"
#ifdef MCPC_MUJOCO_RENDERER
#include "mcpc/mujoco/renderer.hpp"
#endif
#include "mcpc/control/described_robot.hpp"
#include "mcpc/control/motion_input.hpp"
#include "mcpc/control/mpc_reference.hpp"
#include "mcpc/math/stats.hpp"
#include "mcpc/mujoco/robot_mjcf.hpp"
#include "mcpc/mujoco/scene.hpp"
#include "mcpc/robot/whole_body_ik.hpp"
#include "mcpc/sim/robot_motion_fit.hpp"
#include "mcpc/sim/scenario_simulation.hpp"

#ifndef MCPC_SOURCE_MODEL_DIR
#define MCPC_SOURCE_MODEL_DIR ""
#endif
#ifndef MCPC_INSTALLED_MODEL_DIR
#define MCPC_INSTALLED_MODEL_DIR ""
#endif

namespace mcpc::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool file_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

// max over a run in which a NaN, once seen, stays: a non-finite figure is never a pass.
void max_keeping_nan(double& m, double v) {
  if (std::isnan(m)) return;
  if (!(v <= m)) m = v;
}

// The description file of a run: the options' robot, else the humanoid's beside its models.
std::string robot_file(const HumanoidSimOptions& opt) {
  opt.validate();  // the options first: they need no file
  if (!opt.robot.empty()) return opt.robot;
  const std::string path = opt.model_dir + "/../robots/mcpc_humanoid.yaml";
  if (!file_exists(path)) {
    throw std::runtime_error("humanoid description not found: " + path +
                             " (set MCPC_MODEL_DIR to the folder of mcpc_humanoid.urdf, or give "
                             "a robot description)");
  }
  return path;
}

// The MuJoCo names of a described robot's model.
struct RobotMujocoNames {
  std::string mjcf, mjcf_text, asset_dir, contact_class, imu_site;
  std::array<std::string, kNumStandardLimbs> ft_sites, grasp_bodies, grasp_sites;
  std::array<std::vector<std::string>, kNumStandardLimbs> limb_geoms;
  double hinge_half_width = 0.04;
};

RobotMujocoNames mujoco_names(const robot::DescribedRobot& r) {
  const robot::RobotDescription& d = r.description();
  const robot::MujocoDescription& m = d.mujoco;
  RobotMujocoNames n;
  if (m.model.empty()) {  // generated from the URDF and the description
    RobotMjcf g = make_robot_mjcf(r);
    n.mjcf_text = std::move(g.xml);
    n.asset_dir = ".";
    n.contact_class = g.contact_class;
    n.imu_site = g.imu_site;
    n.ft_sites = g.ft_sites;
    n.grasp_sites = g.grasp_sites;
    n.grasp_bodies = g.grasp_bodies;
    n.limb_geoms = g.limb_geoms;
    bool width_set = false;
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const robot::LimbDescription& ld = d.limbs[static_cast<std::size_t>(l)];
      if (ld.grasp.present) {
        if (width_set && 0.5 * ld.grasp_width != n.hinge_half_width) {
          r.fail(ld.grasp.at, "the hands' grasp widths differ (the simulated grip has one width)");
        }
        n.hinge_half_width = 0.5 * ld.grasp_width;
        width_set = true;
      }
      if (ld.present && n.limb_geoms[static_cast<std::size_t>(l)].empty()) {
        r.fail(ld.end.at, std::string("limbs.") + limb_name(l) +
                              ".contact missing: the generated model's collision box of the limb");
      }
    }
    return n;
  }
  n.mjcf = m.model;
  const std::size_t slash = m.model.find_last_of('/');
  n.asset_dir = slash == std::string::npos ? "." : m.model.substr(0, slash);
  n.contact_class = m.contact_class;
  n.imu_site = m.imu_site.empty() ? r.imu_frame() : m.imu_site;
  bool width_set = false;
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const robot::LimbDescription& ld = d.limbs[li];
    if (!ld.present) continue;
    n.ft_sites[li] = m.ft_sites[li].empty() ? r.ft_frame(l) : m.ft_sites[li];
    n.grasp_sites[li] = m.grasp_sites[li].empty() ? r.grasp_frame(l) : m.grasp_sites[li];
    n.grasp_bodies[li] = ld.grasp.present ? m.grasp_bodies[li] : "";
    n.limb_geoms[li] = m.limb_geoms[li];
    if (ld.grasp.present) {
      if (n.grasp_bodies[li].empty()) {
        r.fail(m.at, std::string("grasp_bodies.") + limb_name(l) +
                         " missing: the body of your MJCF that holds a grasped bar");
      }
      const double half = 0.5 * ld.grasp_width;
      if (width_set && half != n.hinge_half_width) {
        r.fail(ld.grasp.at, "the hands' grasp widths differ (the simulated grip has one width)");
      }
      n.hinge_half_width = half;
      width_set = true;
    }
    if (n.limb_geoms[li].empty()) {
      r.fail(m.at, std::string("limb_geoms.") + limb_name(l) +
                       " missing: the geoms of your MJCF with which the limb touches the world");
    }
  }
  return n;
}

}  // namespace

void realistic_sensor_noise(MujocoRobotParams& p) {
  // Orders of magnitude of a humanoid's sensors (docs/mujoco.md): 6-axis F/T with ~0.5 % of
  // its 2 kN range as noise and a few N of residual offset, a MEMS IMU behind an attitude filter,
  // 17-bit encoders.
  p.ft_noise.force_std = Vector3d::Constant(2.0);
  p.ft_noise.force_bias = Vector3d(3.0, -2.0, 5.0);
  p.ft_noise.moment_std = Vector3d::Constant(0.2);
  p.ft_noise.moment_bias = Vector3d(0.3, -0.2, 0.1);
  p.imu_noise.orientation_std = 0.002;
  p.imu_noise.orientation_bias = Vector3d(0.003, -0.003, 0.0);
  p.imu_noise.yaw_drift_rate = 0.001;
  p.imu_noise.gyro_std = Vector3d::Constant(0.01);
  p.imu_noise.gyro_bias = Vector3d::Constant(0.002);
  p.imu_noise.accelerometer_std = Vector3d::Constant(0.05);
  p.encoder_noise.quantization = 2.0 * M_PI / 131072.0;
  p.encoder_noise.std = 1e-4;
}

std::string default_model_dir() {
  if (const char* env = std::getenv("MCPC_MODEL_DIR")) return env;
  const std::string source = MCPC_SOURCE_MODEL_DIR;
  if (!source.empty() && file_exists(source + "/mcpc_humanoid.urdf")) return source;
  // ':'-separated: the install prefix this library was configured with, then the .deb's /usr
  // (cpack installs under /usr whatever CMAKE_INSTALL_PREFIX said at build time).
  const std::string installed = MCPC_INSTALLED_MODEL_DIR;
  std::string first;
  for (std::size_t begin = 0; begin <= installed.size();) {
    const std::size_t end = std::min(installed.find(':', begin), installed.size());
    const std::string dir = installed.substr(begin, end - begin);
    if (first.empty()) first = dir;
    if (!dir.empty() && file_exists(dir + "/mcpc_humanoid.urdf")) return dir;
    begin = end + 1;
  }
  return first;
}

WholeBodyControllerParams humanoid_controller_params(const motion::Motion& motion) {
  WholeBodyControllerParams p;
  apply_controller_settings(motion.controller, p.controller);
  return p;
}

struct HumanoidLoop::Impl {
  Impl(const motion::Motion& m, const motion::MotionFit& fit)
      : fitted(motion::fit_motion(m, fit)), input(fitted) {}
  motion::Motion fitted;  // the motion fitted to the robot (MotionInput keeps a reference)
  MotionInput input;
  std::unique_ptr<SceneAnimator> animator;
  std::unique_ptr<GraspManager> grasps;
  std::unique_ptr<MpcReferenceSource> mpc;  // HumanoidSimOptions::mpc_rate > 0
  std::vector<double> mpc_times;            // [us] per solve (reserved)
  // The planner's references: the MPC's plan, or the motion's own.
  const CentroidalReferenceSource& references() const noexcept {
    return mpc ? static_cast<const CentroidalReferenceSource&>(*mpc) : input.references();
  }
};

const GraspManager* HumanoidLoop::grasps() const noexcept { return impl_->grasps.get(); }
const MpcReferenceSource* HumanoidLoop::mpc() const noexcept { return impl_->mpc.get(); }
const std::vector<double>& HumanoidLoop::mpc_update_times() const noexcept {
  return impl_->mpc_times;
}

HumanoidLoop::HumanoidLoop(const motion::Motion& input_motion, const HumanoidSimOptions& opt)
    : motion_(&input_motion),
      options_(opt),
      params_(opt.controller),
      described_(std::make_unique<robot::DescribedRobot>(
          robot::DescribedRobot::from_file(robot_file(opt)))),
      model_(described_->shared_model()),
      impl_(std::make_unique<Impl>(input_motion, robot_motion_fit(*described_))) {
  motion_ = &impl_->fitted;
  const motion::Motion& motion = *motion_;
  if (motion.centroidal_only) {
    throw std::invalid_argument("motion '" + motion.name +
                                "' is centroidal-only (trajectory generation, e.g. the cartwheel "
                                "of Fig. 8): it has no full-body execution");
  }
  const robot::DescribedRobot& described = *described_;
  const robot::RobotModel& model = *model_;
  apply_robot_description(described, params_);
  {
    std::array<bool, kNumStandardLimbs> has_ft{};
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      has_ft[static_cast<std::size_t>(l)] = !params_.limbs[static_cast<std::size_t>(l)].ft.empty();
    }
    opt.validate_for(motion, model.num_joints(), has_ft);
  }

  const motion::ContactSequence& seq = motion.sequence;
  const motion::ReferenceTimeline& timeline = impl_->input.timeline();
  dt_ = params_.controller.planner.control_dt;
  t0_ = t_ = seq.start_time();
  params_.controller.planner.mass = (1.0 + opt.mass_error) * model.total_mass();

  const Eigen::VectorXd posture = described.posture();

  // Rest poses of free limbs (where an approach starts): the crouch's limb frames relative to
  // its CoM and base orientation.
  robot::Configuration q0 = model.neutral_configuration();
  q0.joints = posture;
  std::array<robot::Pose, kNumStandardLimbs> crouch_end{}, crouch_grasp{};
  Vector3d crouch_com;
  {
    robot::Kinematics kin(model);
    kin.update(q0);
    crouch_com = kin.com();
    impl_->input.set_approach_params(opt.approach);
    impl_->input.set_weight_params(opt.contact_weights);
    impl_->input.set_environment_motion_known(opt.controller_knows_environment_motion);
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      const WholeBodyLimbFrames& frames = params_.limbs[li];
      if (frames.end.empty()) continue;
      crouch_end[li] = kin.frame_pose(model.frame_index(frames.end));
      crouch_grasp[li] =
          frames.grasp.empty() ? crouch_end[li] : kin.frame_pose(model.frame_index(frames.grasp));
      auto relative = [&](const robot::Pose& p) {
        robot::Pose r;
        r.rotation = p.rotation;  // base = identity in q0
        r.position = p.position - crouch_com;
        return r;
      };
      impl_->input.set_rest_pose(l, relative(crouch_end[li]), relative(crouch_grasp[li]));
    }
  }

  // Initial configuration (offline IK, no velocity limits): CoM and base orientation of the
  // first reference, every limb with a target at t0 (contacts; a hand that starts ready for its
  // first contact) on it. Solved as a homotopy from the crouch placed at the reference: the
  // targets move there in stages, so large hand reorientations do not end in a local minimum.
  const CentroidalReference r0 = timeline.sample(t0_);
  const Matrix3d base0 = so3::from_euler_zyx(r0.euler);
  q0.base_rotation = base0;
  q0.base_position = r0.com - base0 * crouch_com;
  const WholeBodyInput& in0 = impl_->input.update(t0_);
  robot::WholeBodyIkParams ikp;
  ikp.max_iterations = 300;
  ikp.posture_gain = 0.0;
  ikp.max_tasks = 2 + kNumStandardLimbs;
  robot::WholeBodyIk ik(model, ikp);
  ik.set_target_position(ik.add_com_task(Vector3d::Constant(10.0)), r0.com);
  ik.set_target_rotation(ik.add_base_orientation_task(Vector3d::Constant(10.0)), base0);
  std::array<int, kNumStandardLimbs> task{}, task_frame{};
  std::array<Vector6d, kNumStandardLimbs> task_weight{};
  std::array<robot::Pose, kNumStandardLimbs> from{};
  task.fill(-1);
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    if (!in0.limbs[li].active) continue;
    const WholeBodyLimbFrames& frames = params_.limbs[li];
    const bool grasp = in0.limbs[li].grasp && !frames.grasp.empty();
    const int f = model.frame_index(grasp ? frames.grasp : frames.end);
    Vector6d weight = Vector6d::Constant(100.0);
    if (in0.limbs[li].free_rotation && frames.free_rotation) {
      weight(grasp ? 4 : 5) = 0.0;  // as WholeBodyController
    }
    task[li] = ik.add_frame_task(f, weight);
    task_frame[li] = f;
    task_weight[li] = weight;
    const robot::Pose& c = grasp ? crouch_grasp[li] : crouch_end[li];
    from[li].rotation = base0 * c.rotation;
    from[li].position = q0.base_position + base0 * c.position;
  }
  ik.set_posture(posture);
  constexpr int kStages = 10;
  auto homotopy = [&](robot::Configuration& q,
                      const std::array<robot::Pose, kNumStandardLimbs>& a) {
    robot::IkResult r;
    for (int k = 1; k <= kStages; ++k) {
      const double s = static_cast<double>(k) / kStages;
      for (int l = 0; l < kNumStandardLimbs; ++l) {
        const std::size_t li = static_cast<std::size_t>(l);
        if (task[li] < 0) continue;
        robot::Pose target;
        target.position = (1.0 - s) * a[li].position + s * in0.limbs[li].position;
        target.rotation =
            a[li].rotation *
            so3::exp(s * so3::log(a[li].rotation.transpose() * in0.limbs[li].rotation));
        ik.set_target(task[li], target);
      }
      r = ik.solve(q);
    }
    return r;
  };
  const robot::Configuration q_start = q0;
  robot::IkResult ir = homotopy(q0, from);
  // A hand the homotopy leaves in a local minimum (joint limits on the way: Atlas's arms have
  // one-sided elbow and forearm ranges) starts again from random joint positions of its own
  // chain (the joints no other limb shares), the same seeds every run: the hands are put on their
  // targets first with the base held, and the whole body follows from there.
  constexpr int kRetries = 128;
  if (ir.status != robot::IkStatus::kConverged) {
    std::vector<int> own[kNumStandardLimbs];
    std::vector<int> uses(static_cast<std::size_t>(model.num_joints()), 0);
    auto chain = [&](int frame) {
      std::vector<int> joints;
      for (int b = model.frame(frame).body; b > 0; b = model.body(b).parent)
        joints.push_back(b - 1);  // joint i moves body i + 1
      return joints;
    };
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const WholeBodyLimbFrames& frames = params_.limbs[static_cast<std::size_t>(l)];
      if (frames.end.empty()) continue;
      for (int j : chain(model.frame_index(frames.end)))
        ++uses[static_cast<std::size_t>(j)];
    }
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      if (task[li] < 0 || !is_hand(l)) continue;
      for (int j : chain(model.frame_index(params_.limbs[li].end))) {
        if (uses[static_cast<std::size_t>(j)] == 1) own[li].push_back(j);
      }
    }
    robot::Kinematics kin(model);
    // The hands alone first (the base free to move but upright), so that the whole-body solve
    // starts with them on their targets and moves the feet and the CoM to theirs.
    robot::WholeBodyIkParams hp = ikp;
    hp.max_tasks = 1 + kNumStandardLimbs;
    robot::WholeBodyIk hands(model, hp);
    hands.set_target_rotation(hands.add_base_orientation_task(Vector3d::Constant(10.0)), base0);
    std::array<int, kNumStandardLimbs> hand_task{};
    hand_task.fill(-1);
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      if (own[li].empty()) continue;
      hand_task[li] = hands.add_frame_task(task_frame[li], task_weight[li]);
      robot::Pose target;
      target.position = in0.limbs[li].position;
      target.rotation = in0.limbs[li].rotation;
      hands.set_target(hand_task[li], target);
    }
    hands.set_posture(posture);
    robot::IkResult best = ir;
    robot::Configuration best_q = q0;
    for (int seed = 1; seed <= kRetries && ir.status != robot::IkStatus::kConverged; ++seed) {
      std::mt19937 rng(static_cast<unsigned>(seed));
      robot::Configuration q = q_start;
      for (const std::vector<int>& joints : own) {
        for (int j : joints) {
          const robot::Joint& jt = model.joint(j);
          const double lo = std::isfinite(jt.lower) ? jt.lower : -M_PI;
          const double hi = std::isfinite(jt.upper) ? jt.upper : M_PI;
          q.joints(j) = std::uniform_real_distribution<double>(lo, hi)(rng);
        }
      }
      if (hands.solve(q).status != robot::IkStatus::kConverged) continue;
      kin.update(q);
      std::array<robot::Pose, kNumStandardLimbs> a = from;
      for (int l = 0; l < kNumStandardLimbs; ++l) {
        const std::size_t li = static_cast<std::size_t>(l);
        if (task[li] >= 0) a[li] = kin.frame_pose(task_frame[li]);
      }
      ir = homotopy(q, a);
      if (ir.status == robot::IkStatus::kConverged) q0 = q;
      if (ir.max_position_error < best.max_position_error) {
        best = ir;
        best_q = q;
      }
    }
    if (ir.status != robot::IkStatus::kConverged) {
      ir = best;
      q0 = best_q;
    }
  }
  // A free rotation (a palm on a wall, a hand round a bar: ContactSpec::free_rotation) is
  // settled by the posture: the homotopy leaves it wherever its path ended (Atlas's 2-axis wrist
  // 0.05 rad from its limit on scaffold_wall), so the solution is moved within what the tasks
  // leave free toward the robot's posture, one posture step and a converged solve at a time.
  bool free = false;
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    free =
        free || (task[li] >= 0 && in0.limbs[li].free_rotation && params_.limbs[li].free_rotation);
  }
  if (free && ir.status == robot::IkStatus::kConverged) {
    constexpr int kPostureSteps = 200;
    ik.set_posture_gain(0.1);
    for (int k = 0; k < kPostureSteps; ++k) {
      robot::Configuration q = q0;
      if (ik.solve(q).status != robot::IkStatus::kConverged) break;
      q0 = q;
    }
    ik.set_posture_gain(0.0);
  }
  if (ir.status != robot::IkStatus::kConverged) {
    std::string worst = "the CoM";
    if (ir.worst_task == 1) worst = "the base orientation";
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      if (ir.worst_task >= 0 && task[static_cast<std::size_t>(l)] == ir.worst_task) {
        worst = limb_name(l);
      }
    }
    // What stops it is usually a joint on its limit: name them.
    std::string limits;
    for (int j = 0; j < model.num_joints(); ++j) {
      const robot::Joint& jt = model.joint(j);
      const double q = q0.joints(j);
      if (q <= jt.lower + 1e-6 || q >= jt.upper - 1e-6) {
        limits += (limits.empty() ? "" : ", ") + jt.name +
                  (q <= jt.lower + 1e-6 ? " (lower)" : " (upper)");
      }
    }
    throw std::invalid_argument(
        "motion '" + motion.name +
        "': no initial posture reaches the first contacts and CoM reference (IK error " +
        std::to_string(ir.max_position_error) + " m, " + std::to_string(ir.max_orientation_error) +
        " rad, worst: " + worst + "; joints on a limit: " + (limits.empty() ? "none" : limits) +
        ")");
  }

  // The IK's nominal posture: the one the robot starts in (the crouch, with the limbs that start
  // on a contact or ready for one where the initial IK put them). With the crouch instead, a hand
  // that starts away from it made the posture term swing the arm and the waist back within
  // 0.1 s of the start, and the jolt rocked the humanoid on its feet (scaffold_wall).
  if (params_.posture.size() == 0) params_.posture = q0.joints;

  // The robot in its scene.
  const RobotMujocoNames names = mujoco_names(described);
  MujocoRobotParams rp;
  SceneOptions so;
  so.robot_mjcf = names.mjcf;
  so.robot_mjcf_text = names.mjcf_text;
  so.grasp_hinge = opt.grasp_hinge;
  so.contact_class = names.contact_class;
  so.grasp_bodies = names.grasp_bodies;
  so.torsional_friction = described.description().contact.friction[1];
  so.rolling_friction = described.description().contact.friction[2];
  so.terrain = opt.terrain;
  const Scene scene = make_scene(motion, so);
  rp.scene_xml = scene.xml;
  rp.asset_dir = names.asset_dir;
  rp.physics_dt = opt.physics_dt;
  rp.control_dt = dt_;
  for (int j = 0; j < model.num_joints(); ++j)
    rp.joint_names.push_back(model.joint(j).name);
  rp.ft_sites = names.ft_sites;
  rp.imu_site = names.imu_site;
  rp.limb_geoms = names.limb_geoms;
  rp.seed = opt.seed;
  if (opt.sensor_noise) realistic_sensor_noise(rp);
  robot_ = std::make_unique<MujocoRobot>(rp);
  impl_->animator = std::make_unique<SceneAnimator>(motion, robot_->model());
  if (impl_->animator->num_moving() > 0) {
    robot_->set_pre_step_hook(&SceneAnimator::hook, impl_->animator.get());
  }
  // The physics clock starts at 0 and runs settle_time before the motion's t0.
  const int settle = static_cast<int>(std::lround(opt.settle_time / dt_));
  impl_->animator->set_clock_offset(t0_ - settle * dt_);
  impl_->animator->set_start_time(t0_);  // the surfaces wait at their t0 poses while it settles
  robot_->reset(q0);
  if (impl_->animator->num_moving() > 0) {  // moving surfaces where the physics clock starts
    impl_->animator->place(robot_->data(), t0_, false);
    mj_forward(robot_->model(), robot_->data());
  }
  if (!scene.grasp_welds.empty()) {
    GraspOptions go;
    go.capture_distance = opt.grasp_capture_distance;
    go.force_limit = opt.grasp_force_limit;
    go.grasp_sites = names.grasp_sites;
    go.hinge_half_width = names.hinge_half_width;
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      go.free_rotation[li] = params_.limbs[li].free_rotation;
    }
    impl_->grasps = std::make_unique<GraspManager>(motion, *robot_, go);
    impl_->grasps->update(t0_);  // bars held from the start
  }
  JointCommands hold(robot_->layout());
  for (int j = 0; j < model.num_joints(); ++j) {
    hold.positions[static_cast<std::size_t>(j)] = q0.joints(j);
  }
  for (int i = 0; i < settle; ++i) {
    robot_->write(hold);
    robot_->advance();
  }
  wbc_ = std::make_unique<WholeBodyController>(model, robot_->layout(), params_);
  sensors_ = SensorReadings(robot_->layout());
  robot_->read(sensors_);
  const WholeBodyInput& first = impl_->input.update(t0_);
  if (opt.mpc_rate > 0.0) {
    MpcReferenceParams mp;
    mp.mpc = CentroidalMpcParams::from_planner(params_.controller.planner);
    mp.mpc.horizon_steps = opt.mpc_steps;
    mp.mpc.horizon_dt = opt.mpc_horizon / opt.mpc_steps;
    mp.mpc.max_iterations = 200;
    mp.rate = opt.mpc_rate;
    impl_->mpc = std::make_unique<MpcReferenceSource>(impl_->fitted, impl_->input.references(), mp);
    impl_->mpc->set_environment_motion_known(opt.controller_knows_environment_motion);
    const double duration = opt.end_time(impl_->fitted) - t0_;
    impl_->mpc_times.reserve(static_cast<std::size_t>(4.0 * duration * opt.mpc_rate) + 1024);
    // The first plan before the reset pulls the planner's first horizon: from the reference at
    // rest, where the robot stands after settling.
    const CentroidalReference r0 = impl_->input.references().reference(t0_);
    CentroidalPlanState s0;
    s0.com = r0.com;
    s0.euler = r0.euler;
    const auto a = std::chrono::steady_clock::now();
    impl_->mpc->update(t0_, s0, impl_->input.contact_mask(), true);
    impl_->mpc_times.push_back(
        1e-3 * static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                       std::chrono::steady_clock::now() - a)
                                       .count()));
  }
  if (!wbc_->reset(sensors_, first, t0_, impl_->references(), q0.joints)) {
    throw std::runtime_error(std::string("WholeBodyController::reset: ") + wbc_->output().message);
  }
}

HumanoidLoop::~HumanoidLoop() = default;

const WholeBodyInput& HumanoidLoop::input() const noexcept { return impl_->input.input(); }
const contact::ContactSet& HumanoidLoop::contacts() const noexcept {
  return impl_->input.contacts();
}
unsigned HumanoidLoop::contact_mask() const noexcept { return impl_->input.contact_mask(); }
const motion::ReferenceTimeline& HumanoidLoop::timeline() const noexcept {
  return impl_->input.timeline();
}

const WholeBodyOutput& HumanoidLoop::step() noexcept {
  if (options_.push_time >= 0.0 && !pushed_ && t_ >= options_.push_time - 1e-9) {
    robot_->apply_push(options_.push);
    pushed_ = true;
  }
  const SensorFault& f = options_.fault;
  const bool faulty =
      f.kind != SensorFault::Kind::kNone && t_ >= f.time - 1e-9 && t_ < f.time + f.duration - 1e-9;
  if (!(faulty && f.kind == SensorFault::Kind::kDroppedCycles)) robot_->read(sensors_);
  if (faulty) {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    const std::size_t i = static_cast<std::size_t>(std::max(0, f.index));
    switch (f.kind) {
      case SensorFault::Kind::kFtSpike:
        if (i < sensors_.ft.size()) sensors_.ft[i].force.z() += f.magnitude;
        break;
      case SensorFault::Kind::kImuNan:
        sensors_.imu.orientation = Eigen::Quaterniond(kNaN, kNaN, kNaN, kNaN);
        sensors_.imu.angular_velocity.setConstant(kNaN);
        sensors_.imu.linear_acceleration.setConstant(kNaN);
        break;
      case SensorFault::Kind::kFrozenEncoder:
        if (i < sensors_.joint_positions.size()) {
          if (!frozen_set_) frozen_value_ = sensors_.joint_positions[i];
          frozen_set_ = true;
          sensors_.joint_positions[i] = frozen_value_;
        }
        break;
      case SensorFault::Kind::kEncoderBias:
        if (i < sensors_.joint_positions.size()) sensors_.joint_positions[i] += f.magnitude;
        break;
      default:
        break;
    }
  }
  // Free hands hold their rest pose in the body frame: the last cycle's desired CoM and
  // orientation (MotionInput::set_body_frame).
  const CentroidalState& body = wbc_->controller_output().desired;
  impl_->input.set_body_frame(body.com, body.rotation);
  const WholeBodyInput& in = impl_->input.update(t_);
  if (impl_->mpc) {  // replans when due, from the planner's state r^p
    const auto a = std::chrono::steady_clock::now();
    const bool solved =
        impl_->mpc->update(t_, wbc_->controller().planner().state(), impl_->input.contact_mask());
    if (solved && impl_->mpc_times.size() < impl_->mpc_times.capacity()) {
      impl_->mpc_times.push_back(
          1e-3 * static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                         std::chrono::steady_clock::now() - a)
                                         .count()));
    }
  }
  const WholeBodyOutput& o = wbc_->update(sensors_, in, impl_->references());
  robot_->write(o.command);
  robot_->advance();
  t_ += dt_;
  if (impl_->grasps) impl_->grasps->update(t_);
  return o;
}

HumanoidRunResult run_humanoid(const motion::Motion& motion, const HumanoidSimOptions& opt) {
  HumanoidLoop loop(motion, opt);
  const robot::RobotModel& model = loop.model();
  MujocoRobot& robot = loop.robot();
  const WholeBodyControllerParams& params = loop.params();
  const motion::ReferenceTimeline& timeline = loop.timeline();
  const contact::ContactSet& set = loop.contacts();
  const WholeBodyInput& in = loop.input();
  const motion::ContactSequence& seq = loop.motion().sequence;  // fitted to the robot
  const double dt = params.controller.planner.control_dt;
  const double t0 = loop.start_time();

  // Pictures (when the renderer is built).
#ifdef MCPC_MUJOCO_RENDERER
  std::unique_ptr<OffscreenRenderer> renderer;
  std::unique_ptr<VideoWriter> video;
  Filmstrip film(std::max(1, opt.filmstrip_frames));
  CameraTracker camera;
  const int width = 640, height = 480;
  if (!opt.filmstrip_path.empty() || !opt.video_path.empty()) {
    renderer = std::make_unique<OffscreenRenderer>(robot.model(), width, height);
    if (!opt.video_path.empty()) {
      video = std::make_unique<VideoWriter>(opt.video_path, width, height, opt.video_fps);
    }
  }
#else
  if (!opt.filmstrip_path.empty() || !opt.video_path.empty()) {
    throw std::runtime_error(
        "pictures need the renderer (mcpc::mujoco built with libosmesa6-dev and libpng-dev)");
  }
#endif

  robot::Kinematics truth_kin(model);
  std::array<int, kNumStandardLimbs> end_frames{};
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    end_frames[static_cast<std::size_t>(l)] =
        model.frame_index(params.limbs[static_cast<std::size_t>(l)].end);
  }
  HumanoidRunResult res;
  res.name = motion.name;
  // The duration is bounded (HumanoidSimOptions::kMaxDuration), the log by max_log_samples.
  const double end = opt.end_time(motion);
  const int steps = static_cast<int>(std::ceil((end - t0) / dt - 1e-9));
  res.log_every = static_cast<int>((static_cast<std::size_t>(steps) + opt.max_log_samples - 1) /
                                   opt.max_log_samples);
  res.log_every = std::max(1, res.log_every);
  res.log.reserve(static_cast<std::size_t>(steps / res.log_every + 1));
  std::vector<double> update_us;
  update_us.reserve(static_cast<std::size_t>(steps));
  std::array<double, kNumStandardLimbs> wrench_sq{};
  std::array<int, kNumStandardLimbs> wrench_n{};
  // Sec. V-F and V-G accumulators (evaluation).
  robot::Matrix6Xd cmm(6, model.num_velocities());
  Eigen::VectorXd v_true(model.num_velocities());
  const Vector3d inertia = params.controller.planner.inertia;
  double sum_base = 0.0, sum_all = 0.0, sum_euler = 0.0, sum_cmd = 0.0;
  robot::Kinematics cmd_kin(model);
  robot::Configuration q_prev = loop.controller().commanded_configuration();
  Eigen::VectorXd dv_cmd(model.num_velocities());
  double sum_pf = 0.0, sum_pm = 0.0, sum_df = 0.0, sum_dm = 0.0;
#ifdef MCPC_MUJOCO_RENDERER
  const int frame_every = std::max(1, static_cast<int>(std::lround(1.0 / (opt.video_fps * dt))));
  const int film_every = std::max(1, steps / std::max(1, opt.filmstrip_frames - 1));
#endif
  std::unique_ptr<ReplayRecorder> replay;
  const auto wall0 = std::chrono::steady_clock::now();
  int k = 0;
  for (; k < steps; ++k) {
    const double t = loop.time();
    const WholeBodyOutput& o = loop.step();
    update_us.push_back(o.times.total);
    if (o.status != WholeBodyStatus::kOk) ++res.not_ok;
    if (opt.fault.kind != SensorFault::Kind::kNone && t >= opt.fault.time - 1e-9 &&
        t < opt.fault.time + opt.fault.duration + 0.1) {
      if (o.status != WholeBodyStatus::kOk && res.fault_message.empty()) {
        res.fault_message = o.message;
      }
      res.fault_degraded += o.status == WholeBodyStatus::kDegraded ? 1 : 0;
      res.fault_holding += o.status == WholeBodyStatus::kHolding ? 1 : 0;
    }
    if (o.status == WholeBodyStatus::kHolding) ++res.holding;

    const GroundTruth& gt = robot.ground_truth();
    const ControllerOutput& co = loop.controller().controller_output();
    HumanoidSample s;
    s.t = t + dt;
    s.com_ref = timeline.sample(s.t).com;
    s.com_planned = co.planned.com;
    s.com_desired = co.desired.com;
    s.com_estimated = o.actual.com;
    s.com_true = gt.com;
    s.euler_true = so3::to_euler_zyx(gt.base_rotation);
    s.tilt_deg = std::acos(std::clamp(gt.base_rotation(2, 2), -1.0, 1.0)) * 180.0 / M_PI;
    s.contact_mask = loop.contact_mask();
    truth_kin.update(gt.configuration());
    {
      // Sec. V-F: the angular momentum of the full robot against the model of eq. (6)-(7).
      v_true.head<3>() = gt.base_linear_velocity;
      v_true.segment<3>(3) = gt.base_angular_velocity;
      for (int j = 0; j < model.num_joints(); ++j) {
        v_true(robot::kBaseDof + j) = gt.joint_velocities[static_cast<std::size_t>(j)];
      }
      truth_kin.centroidal_momentum_matrix(cmm);
      const Vector3d w = gt.base_angular_velocity;
      const Vector3d l_all = cmm.bottomRows<3>() * v_true;
      const Vector3d l_base = cmm.block<3, 3>(3, 3) * w;
      const Vector3d l_model = inertia.cwiseProduct(w);
      // ZYX Euler rates from w: w = [Rz Ry e_x, Rz e_y, e_z] alphadot, alpha = (roll, pitch, yaw).
      const Vector3d a = s.euler_true;
      const Matrix3d rz = Eigen::AngleAxisd(a.z(), Vector3d::UnitZ()).toRotationMatrix();
      const Matrix3d ry = Eigen::AngleAxisd(a.y(), Vector3d::UnitY()).toRotationMatrix();
      Matrix3d k;
      k.col(0) = rz * ry * Vector3d::UnitX();
      k.col(1) = rz * Vector3d::UnitY();
      k.col(2) = Vector3d::UnitZ();
      const Vector3d alpha_dot = k.partialPivLu().solve(w);
      sum_base += (l_base - l_model).norm();
      sum_all += (l_all - l_model).norm();
      sum_euler += (l_model - inertia.cwiseProduct(alpha_dot)).norm();
      // The same deviation for the IK's commanded motion over this cycle.
      const robot::Configuration& q_cmd = loop.controller().commanded_configuration();
      dv_cmd.head<3>() = (q_cmd.base_position - q_prev.base_position) / dt;
      dv_cmd.segment<3>(3) = so3::log(q_cmd.base_rotation * q_prev.base_rotation.transpose()) / dt;
      dv_cmd.tail(model.num_joints()) = (q_cmd.joints - q_prev.joints) / dt;
      cmd_kin.update(q_cmd);
      sum_cmd += (cmd_kin.centroidal_momentum(dv_cmd).tail<3>() -
                  inertia.cwiseProduct(dv_cmd.segment<3>(3)))
                     .norm();
      q_prev.base_position = q_cmd.base_position;
      q_prev.base_rotation = q_cmd.base_rotation;
      q_prev.joints = q_cmd.joints;
      // Sec. V-G: projection errors of the planned and the desired resultant wrenches.
      const Vector6d dp = co.planned_wrench - co.projected_wrench;
      const Vector6d dd = co.desired_wrench - co.distributed_wrench;
      sum_pf += dp.head<3>().norm();
      sum_pm += dp.tail<3>().norm();
      sum_df += dd.head<3>().norm();
      sum_dm += dd.tail<3>().norm();
    }
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      s.limb_target[li] = in.limbs[li].position;
      s.limb_true[li] = truth_kin.frame_pose(end_frames[li]).position;
      s.limb_compliance[li] = co.limbs[li].compliance_position - in.limbs[li].position;
    }
    s.status = o.status;
    s.times = o.times;
    // ZMPs on the plane of the horizontal feet in contact.
    double h = 0.0;
    int feet = 0;
    bool planar = true;
    Vector6d measured = Vector6d::Zero();
    const Vector3d point = co.desired.com;
    for (int i = 0; i < set.size(); ++i) {
      const int l = set[i].limb();
      if (!is_foot(l)) continue;
      planar = planar && set[i].rotation()(2, 2) > 1.0 - 1e-6;
      h += set[i].position().z();
      ++feet;
    }
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      s.limb_desired[li] = co.limbs[li].desired_wrench_local;
      s.limb_measured[li] = o.measured_wrench[li];
      if (set.find(l) != nullptr) {
        const Vector3d df =
            co.limbs[li].desired_wrench_local.head<3>() - o.measured_wrench[li].head<3>();
        wrench_sq[li] += df.squaredNorm();
        ++wrench_n[li];
        const Vector3d at = in.limbs[li].position;
        measured += shift_moment(o.measured_wrench_world[li], at, point);
      }
    }
    if (feet > 0 && planar) {
      h /= feet;
      Vector6d wp = co.planned_wrench;
      wp(2) += params.controller.planner.mass * kGravity;
      Vector6d wd = co.distributed_wrench;
      wd(2) += params.controller.planner.mass * kGravity;
      const Vector3d dist_point =
          params.controller.distribute_about_actual_com ? o.actual.com : co.desired.com;
      s.zmp_planned = zmp_on_plane(wp, co.planned.com, h);
      s.zmp_desired = zmp_on_plane(wd, dist_point, h);
      s.zmp_measured = zmp_on_plane(measured, point, h);
    } else {
      s.zmp_planned = s.zmp_desired = s.zmp_measured = Vector3d::Constant(kNaN);
    }
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      const Vector3d f = gt.limb_contact_wrench[li].head<3>();
      s.limb_force_true[li] = f;
      res.peak_force[li] = std::max(res.peak_force[li], f.norm());
      const contact::Contact* c = set.find(l);
      if (c == nullptr) continue;
      // Normal force: along the contact normal for a surface, the whole grip for a bar.
      const motion::PhaseInfo info = seq.phase(l, t);
      const bool grasp =
          info.contact != nullptr && info.contact->kind == motion::ContactKind::kGrasp;
      const double normal = grasp ? f.norm() : f.dot(c->rotation().col(2));
      res.peak_normal_force[li] = std::max(res.peak_normal_force[li], normal);
    }
    max_keeping_nan(res.max_tilt_deg, s.tilt_deg);
    max_keeping_nan(res.max_com_error, (gt.com - co.desired.com).norm());
    max_keeping_nan(res.max_estimate_error, (o.actual.com - gt.com).norm());
    if (k % res.log_every == 0) res.log.push_back(s);
    if (opt.replay_rate > 0.0) {
      const robot::Configuration q_true = gt.configuration();
      if (!replay) {  // after a step: the MuJoCo state and the ground truth agree
        replay = std::make_unique<ReplayRecorder>(std::make_shared<robot::RobotModel>(model),
                                                  end_frames, seq, robot.model(), robot.data(),
                                                  q_true, opt.replay_rate, dt);
        replay->set_robot_name(loop.robot_description().description().name);
      }
      ReplayRecorder::Cycle c;
      c.t = s.t;
      c.q = &q_true;
      c.kin = &truth_kin;
      c.d = robot.data();
      c.com_true = s.com_true;
      c.com_desired = s.com_desired;
      c.com_planned = s.com_planned;
      c.com_ref = s.com_ref;
      c.zmp_measured = s.zmp_measured;
      for (std::size_t l = 0; l < kNumStandardLimbs; ++l) {  // slots 4-7 are not set
        c.measured[l] = s.limb_measured[l];
        c.desired[l] = s.limb_desired[l];
      }
      c.contact_mask = s.contact_mask;
      c.status = s.status;
      c.times = s.times;
      c.tilt_deg = s.tilt_deg;
      replay->cycle(c);
    }

#ifdef MCPC_MUJOCO_RENDERER
    const CameraView& view = camera.update(gt.com, dt);
    const bool video_frame = video && k % frame_every == 0;
    const bool film_frame = !opt.filmstrip_path.empty() && k % film_every == 0;
    if (renderer && (video_frame || film_frame)) {
      const Image& image = renderer->render(robot.data(), view);
      if (video_frame) video->write(image);
      if (film_frame) film.add(image);
    }
#endif

    // Falls: anything but the allowed limb geoms touching the environment, a hand touching
    // while it has no contact in C^d, or a tilt beyond fall_tilt_deg.
    // A diverged simulation (MuJoCo resets the state on a bad qacc) ends the run at once: what
    // follows is not the robot's motion.
    if (gt.physics_warnings > 0 || !gt.com.allFinite() || !gt.base_rotation.allFinite()) {
      res.diverged = true;
      res.diverged_reason =
          gt.physics_warnings > 0
              ? std::to_string(gt.physics_warnings) + " MuJoCo warning(s)" +
                    (robot.last_warning().empty() ? std::string() : ": " + robot.last_warning())
              : std::string("the simulated state is not finite");
      res.diverged_time = s.t;
      ++k;
      break;
    }
    std::string why;
    if (gt.foreign_contacts > 0) {
      why = std::string("'") + gt.first_foreign_geom + "' touched the environment";
    }
    for (int l = 0; l < kNumStandardLimbs && why.empty(); ++l) {
      // A hand may touch down up to kTouchSlack before its contact phase (as a foot lands early
      // on a step) and stay on it while it backs off (retreat_time); otherwise it must touch
      // only in C^d.
      constexpr double kTouchSlack = 0.1;
      const double release_slack = std::max(kTouchSlack, opt.approach.retreat_time);
      if (is_hand(l) && gt.limb_contacts[static_cast<std::size_t>(l)] > 0 &&
          set.find(l) == nullptr && !seq.in_contact(l, s.t + kTouchSlack) &&
          !seq.in_contact(l, s.t - release_slack)) {
        why = std::string(limb_name(l)) + " touched the environment without a planned contact";
      }
    }
    if (why.empty() && loop.grasps() != nullptr) {
      const GraspManager& g = *loop.grasps();
      if (g.count(GraspEvent::Kind::kSlipped) > 0) {
        why = "a grasp slipped (grip force above " + std::to_string(opt.grasp_force_limit) + " N)";
      } else if (g.count(GraspEvent::Kind::kMissed) > 0) {
        why = "a hand missed its bar";
      }
    }
    if (why.empty() && !(s.tilt_deg <= opt.fall_tilt_deg)) {  // NaN is a fall
      why = "base tilted " + std::to_string(s.tilt_deg) + " deg";
    }
    if (!why.empty()) {
      res.fell = true;
      res.fall_reason = why;
      res.fall_time = s.t;
      ++k;
      break;
    }
  }
  res.reached_end = k == steps && !res.fell && !res.diverged;
  if (replay) res.replay = replay->log();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res.sim_time = k * dt;
  res.realtime_factor = wall > 0.0 ? res.sim_time / wall : 0.0;
  const Vector3d c_end = robot.ground_truth().com;
  res.final_com_error = (c_end - timeline.sample(t0 + res.sim_time).com).norm();
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    res.wrench_rms[li] = wrench_n[li] > 0 ? std::sqrt(wrench_sq[li] / wrench_n[li]) : 0.0;
  }
  if (const GraspManager* g = loop.grasps()) {
    res.grasps = g->count(GraspEvent::Kind::kEngaged);
    res.grasp_slips = g->count(GraspEvent::Kind::kSlipped);
    res.grasp_misses = g->count(GraspEvent::Kind::kMissed);
    for (const GraspEvent& e : g->events()) {
      if (e.kind == GraspEvent::Kind::kReleased) {
        res.max_grasp_release_force = std::max(res.max_grasp_release_force, e.force);
      }
      if (e.kind == GraspEvent::Kind::kEngaged) {
        res.max_grasp_engage_distance = std::max(res.max_grasp_engage_distance, e.distance);
      }
    }
  }
  if (k > 0) {
    const double n = static_cast<double>(k);
    res.momentum_base_error = sum_base / n;
    res.momentum_all_error = sum_all / n;
    res.momentum_euler_error = sum_euler / n;
    res.momentum_commanded_error = sum_cmd / n;
    res.planned_projection_force = sum_pf / n;
    res.planned_projection_moment = sum_pm / n;
    res.desired_projection_force = sum_df / n;
    res.desired_projection_moment = sum_dm / n;
  }
  const auto update_percentile = [&](double p) {
    return update_us.empty()
               ? 0.0
               : math::percentile(update_us, p, math::PercentileMethod::kNearestIndex);
  };
  res.update_p50 = update_percentile(50.0);
  res.update_p99 = update_percentile(99.0);
  res.update_max = update_us.empty() ? 0.0 : *std::max_element(update_us.begin(), update_us.end());
  if (const MpcReferenceSource* mpc = loop.mpc()) {
    const std::vector<double>& mt = loop.mpc_update_times();
    res.mpc_updates = mpc->updates();
    res.mpc_failures = mpc->failures();
    res.mpc_update_p50 =
        mt.empty() ? 0.0 : math::percentile(mt, 50.0, math::PercentileMethod::kNearestIndex);
    res.mpc_update_max = mt.empty() ? 0.0 : *std::max_element(mt.begin(), mt.end());
    for (const double us : mt)
      res.mpc_total += 1e-6 * us;
  }
#ifdef MCPC_MUJOCO_RENDERER
  if (film.size() > 0) film.write_png(opt.filmstrip_path);
  if (video) video->close();
#endif
  return res;
}

}  // namespace mcpc::sim
