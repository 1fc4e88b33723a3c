#include "mcpc/mujoco/humanoid_simulation.hpp"

#include <sys/stat.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/control/described_robot.hpp"
#include "mcpc/control/motion_input.hpp"
#include "mcpc/control/mpc_planner.hpp"
#include "mcpc/control/mpc_reference.hpp"
#include "mcpc/mujoco/grasp.hpp"
#include "mcpc/mujoco/mujoco_robot.hpp"
#include "mcpc/mujoco/robot_mjcf.hpp"
#include "mcpc/mujoco/scene.hpp"
#include "mcpc/robot/whole_body_ik.hpp"
#include "mcpc/sim/robot_motion_fit.hpp"
#include "start_posture.hpp"

#ifndef MCPC_SOURCE_MODEL_DIR
#define MCPC_SOURCE_MODEL_DIR ""
#endif
#ifndef MCPC_INSTALLED_MODEL_DIR
#define MCPC_INSTALLED_MODEL_DIR ""
#endif

namespace mcpc::sim {

namespace {

bool file_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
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
  Impl(const motion::Motion& m, const motion::MotionFit& fit) : fitted(motion::fit_motion(m, fit)) {
    input.emplace(fitted);
  }
  // The motion fitted again (the same object: references to it stay valid), a new input for it.
  void refit(const motion::Motion& m, const motion::MotionFit& fit) {
    input.reset();
    fitted = motion::fit_motion(m, fit);
    input.emplace(fitted);
  }
  motion::Motion fitted;  // the motion fitted to the robot (MotionInput keeps a reference)
  std::optional<MotionInput> input;
  std::array<bool, kMaxLimbs> reversed{};  // the limbs whose grasps are held the other way round
  std::unique_ptr<SceneAnimator> animator;
  std::unique_ptr<GraspManager> grasps;
  robot::Configuration start;               // the initial posture search's solution
  std::unique_ptr<MpcReferenceSource> mpc;  // HumanoidSimOptions::mpc_rate > 0, preview planner
  std::unique_ptr<MpcPlanner> mpc_planner;  // HumanoidSimOptions::planner = kMpc
  std::vector<double> mpc_times;            // [us] per solve (reserved)
  // The planner's references: the MPC's plan, or the motion's own.
  const CentroidalReferenceSource& references() const noexcept {
    return mpc ? static_cast<const CentroidalReferenceSource&>(*mpc) : input->references();
  }
};

const GraspManager* HumanoidLoop::grasps() const noexcept { return impl_->grasps.get(); }
const MpcReferenceSource* HumanoidLoop::mpc() const noexcept { return impl_->mpc.get(); }
const MpcPlanner* HumanoidLoop::mpc_planner() const noexcept { return impl_->mpc_planner.get(); }
const std::vector<double>& HumanoidLoop::mpc_update_times() const noexcept {
  return impl_->mpc_times;
}
const robot::Configuration& HumanoidLoop::start_configuration() const noexcept {
  return impl_->start;
}
bool HumanoidLoop::grasps_reversed(int limb) const noexcept {
  return limb >= 0 && limb < kMaxLimbs && impl_->reversed[static_cast<std::size_t>(limb)];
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
  // A motion may use only the limbs the robot has.
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    if (described.description().limbs[static_cast<std::size_t>(l)].present) continue;
    if (!motion.sequence.phases(l).empty()) {
      throw std::invalid_argument("motion '" + motion.name + "' uses the " + limb_name(l) +
                                  ", which robot '" + described.description().name + "' (" +
                                  described.description().source + ") does not describe (limbs." +
                                  limb_name(l) + ")");
    }
  }
  {
    std::array<bool, kNumStandardLimbs> has_ft{};
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      has_ft[static_cast<std::size_t>(l)] = !params_.limbs[static_cast<std::size_t>(l)].ft.empty();
    }
    opt.validate_for(motion, model.num_joints(), has_ft);
  }

  const motion::ContactSequence& seq = motion.sequence;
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
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      const WholeBodyLimbFrames& frames = params_.limbs[li];
      if (frames.end.empty()) continue;
      crouch_end[li] = kin.frame_pose(model.frame_index(frames.end));
      crouch_grasp[li] =
          frames.grasp.empty() ? crouch_end[li] : kin.frame_pose(model.frame_index(frames.grasp));
    }
  }
  auto configure_input = [&] {
    impl_->input->set_approach_params(opt.approach);
    impl_->input->set_weight_params(opt.contact_weights);
    impl_->input->set_environment_motion_known(opt.controller_knows_environment_motion);
    auto relative = [&](const robot::Pose& p) {
      robot::Pose r;
      r.rotation = p.rotation;  // base = identity in q0
      r.position = p.position - crouch_com;
      return r;
    };
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      if (params_.limbs[li].end.empty()) continue;
      impl_->input->set_rest_pose(l, relative(crouch_end[li]), relative(crouch_grasp[li]));
    }
  };
  configure_input();

  // Initial configuration (offline IK, no velocity limits): CoM and base orientation of the
  // first reference, every limb with a target at t0 (contacts; a hand that starts ready for its
  // first contact) on it. Solved as a homotopy from the crouch placed at the reference: the
  // targets move there in stages, so large hand reorientations do not end in a local minimum.
  const CentroidalReference r0 = impl_->input->timeline().sample(t0_);
  const Matrix3d base0 = so3::from_euler_zyx(r0.euler);
  q0.base_rotation = base0;
  q0.base_position = r0.com - base0 * crouch_com;
  {
    detail::StartPostureProblem start;
    start.model = &model;
    start.limbs = &params_.limbs;
    start.posture = posture;
    start.crouch = q0;
    start.crouch_end = crouch_end;
    start.crouch_grasp = crouch_grasp;
    start.com = r0.com;
    start.base_rotation = base0;
    start.motion_name = motion.name;
    // A bar has no direction (MotionFit::reverse_grasps): when no start is found with the bars
    // held as the motion writes them, the hands that start on one try them the other way round,
    // alone and together, and the start nearest the posture (joint distance) is taken; every
    // later grasp of a reversed hand is held that way too.
    const WholeBodyInput& in0 = impl_->input->update(t0_);
    std::vector<int> on_bar;
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      if (in0.limbs[li].active && in0.limbs[li].grasp) on_bar.push_back(l);
    }
    start.input = &in0;
    try {
      q0 = detail::solve_start_posture(start);
    } catch (const std::invalid_argument& as_written) {
      const robot::Configuration crouch = q0;
      const motion::MotionFit base_fit = robot_motion_fit(described);
      double nearest = std::numeric_limits<double>::infinity();
      motion::MotionFit best_fit = base_fit;
      const unsigned combinations = 1u << on_bar.size();
      for (unsigned c = 1; c < combinations; ++c) {
        motion::MotionFit fit = base_fit;
        for (std::size_t k = 0; k < on_bar.size(); ++k) {
          fit.reverse_grasps[static_cast<std::size_t>(on_bar[k])] = ((c >> k) & 1u) != 0;
        }
        impl_->refit(input_motion, fit);
        configure_input();
        start.input = &impl_->input->update(t0_);
        start.crouch = crouch;
        try {
          const robot::Configuration q = detail::solve_start_posture(start);
          const double d = (q.joints - posture).squaredNorm();
          if (d < nearest) {
            nearest = d;
            best_fit = fit;
            q0 = q;
          }
        } catch (const std::invalid_argument&) {
        }
      }
      const bool found = std::isfinite(nearest);
      if (found) {
        impl_->refit(input_motion, best_fit);
        configure_input();
        impl_->reversed = best_fit.reverse_grasps;
      }
      if (!found) {
        throw std::invalid_argument(
            std::string(as_written.what()) +
            (on_bar.empty() ? "" : " (nor with the bars held the other way round)"));
      }
    }
  }

  // The IK's nominal posture: the one the robot starts in (the crouch, with the limbs that start
  // on a contact or ready for one where the initial IK put them). With the crouch instead, a hand
  // that starts away from it made the posture term swing the arm and the waist back within
  // 0.1 s of the start, and the jolt rocked the humanoid on its feet (scaffold_wall).
  if (params_.posture.size() == 0) params_.posture = q0.joints;
  impl_->start = q0;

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
    for (const SceneElement& e : scene.elements) {
      if (e.kind == SceneElement::Kind::kBar) go.bar_geoms.push_back({e.limb, e.phase, e.name});
    }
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
  const WholeBodyInput& first = impl_->input->update(t0_);
  // The MPC of --planner mpc and of --mpc-rate: the planner's model, the run's horizon.
  CentroidalMpcParams mpc_params = CentroidalMpcParams::from_planner(params_.controller.planner);
  mpc_params.horizon_steps = opt.mpc_steps;
  mpc_params.horizon_dt = opt.mpc_horizon / opt.mpc_steps;
  mpc_params.max_iterations = 200;
  const double duration = opt.end_time(impl_->fitted) - t0_;
  if (opt.planner == CentroidalPlannerKind::kMpc) {
    MpcPlannerParams mp;
    mp.mpc = mpc_params;
    mp.rate = opt.mpc_rate;
    impl_->mpc_planner =
        std::make_unique<MpcPlanner>(impl_->fitted, impl_->input->references(), mp);
    impl_->mpc_planner->set_environment_motion_known(opt.controller_knows_environment_motion);
    const double rate = opt.mpc_rate > 0.0 ? opt.mpc_rate : 1.0 / dt_;
    impl_->mpc_times.reserve(static_cast<std::size_t>(2.0 * duration * rate) + 1024);
  } else if (opt.mpc_rate > 0.0) {
    MpcReferenceParams mp;
    mp.mpc = mpc_params;
    mp.rate = opt.mpc_rate;
    impl_->mpc =
        std::make_unique<MpcReferenceSource>(impl_->fitted, impl_->input->references(), mp);
    impl_->mpc->set_environment_motion_known(opt.controller_knows_environment_motion);
    impl_->mpc_times.reserve(static_cast<std::size_t>(4.0 * duration * opt.mpc_rate) + 1024);
    // The first plan before the reset pulls the planner's first horizon: from the reference at
    // rest, where the robot stands after settling.
    const CentroidalReference r0 = impl_->input->references().reference(t0_);
    CentroidalPlanState s0;
    s0.com = r0.com;
    s0.euler = r0.euler;
    const auto a = std::chrono::steady_clock::now();
    impl_->mpc->update(t0_, s0, impl_->input->contact_mask(), true);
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

const WholeBodyInput& HumanoidLoop::input() const noexcept { return impl_->input->input(); }
const contact::ContactSet& HumanoidLoop::contacts() const noexcept {
  return impl_->input->contacts();
}
unsigned HumanoidLoop::contact_mask() const noexcept { return impl_->input->contact_mask(); }
const motion::ReferenceTimeline& HumanoidLoop::timeline() const noexcept {
  return impl_->input->timeline();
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
  impl_->input->set_body_frame(body.com, body.rotation);
  const WholeBodyInput& in = impl_->input->update(t_);
  if (impl_->mpc) {  // replans when due, from the planner's state r^p
    const auto a = std::chrono::steady_clock::now();
    const bool solved =
        impl_->mpc->update(t_, wbc_->controller().planner().state(), impl_->input->contact_mask());
    if (solved && impl_->mpc_times.size() < impl_->mpc_times.capacity()) {
      impl_->mpc_times.push_back(
          1e-3 * static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                         std::chrono::steady_clock::now() - a)
                                         .count()));
    }
  }
  if (impl_->mpc_planner) {  // the MPC in place of the preview planner
    const WholeBodyOutput& o = wbc_->update(sensors_, in, *impl_->mpc_planner);
    if (impl_->mpc_planner->solved_last() &&
        impl_->mpc_times.size() < impl_->mpc_times.capacity()) {
      impl_->mpc_times.push_back(impl_->mpc_planner->last_solve_us());
    }
    robot_->write(o.command);
    robot_->advance();
    t_ += dt_;
    if (impl_->grasps) impl_->grasps->update(t_);
    return o;
  }
  const WholeBodyOutput& o = wbc_->update(sensors_, in, impl_->references());
  robot_->write(o.command);
  robot_->advance();
  t_ += dt_;
  if (impl_->grasps) impl_->grasps->update(t_);
  return o;
}

}  // namespace mcpc::sim
