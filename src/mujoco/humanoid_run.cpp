// run_humanoid(): one full-body run of a motion on a robot in MuJoCo, HumanoidLoop driven to the
// motion's end, with what the report needs measured on the way (ground truth: evaluation only):
// the log, tilt, CoM and estimate errors, wrench tracking, the paper's Sec. V-F and V-G figures,
// grasps, falls and divergence, the joints at their limits, timing; pictures and the replay when
// asked. The loop itself (the robot, the scene, the start, one control cycle) is
// humanoid_simulation.cpp; the report's formats, humanoid_report.cpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/control/mpc_planner.hpp"
#include "mcpc/control/mpc_reference.hpp"
#include "mcpc/math/stats.hpp"
#include "mcpc/mujoco/grasp.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"
#include "mcpc/mujoco/joint_limits.hpp"
#include "mcpc/mujoco/mujoco_robot.hpp"
#include "mcpc/mujoco/replay.hpp"
#ifdef MCPC_MUJOCO_RENDERER
#include "mcpc/mujoco/renderer.hpp"
#endif
#include "mcpc/sim/scenario_simulation.hpp"

namespace mcpc::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// max over a run in which a NaN, once seen, stays: a non-finite figure is never a pass.
void max_keeping_nan(double& m, double v) {
  if (std::isnan(m)) return;
  if (!(v <= m)) m = v;
}

}  // namespace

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
  // A limb the robot does not have (a robot without hands) is logged at frame 0, the root link's:
  // its wrenches and targets stay zero.
  std::array<int, kNumStandardLimbs> end_frames{};
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::string& end = params.limbs[static_cast<std::size_t>(l)].end;
    end_frames[static_cast<std::size_t>(l)] = end.empty() ? 0 : model.frame_index(end);
  }
  HumanoidRunResult res;
  res.name = motion.name;
  std::vector<std::string> joint_names;
  for (int j = 0; j < model.num_joints(); ++j)
    joint_names.push_back(model.joint(j).name);
  JointLimitMonitor limits(robot.model(), joint_names);
  // The duration is bounded (HumanoidSimOptions::kMaxDuration), the log by max_log_samples.
  const double end = opt.end_time(motion);
  const int steps = static_cast<int>(std::ceil((end - t0) / dt - 1e-9));
  res.log_every = static_cast<int>((static_cast<std::size_t>(steps) + opt.max_log_samples - 1) /
                                   opt.max_log_samples);
  res.log_every = std::max(1, res.log_every);
  res.log.reserve(static_cast<std::size_t>(steps / res.log_every + 1));
  std::vector<double> update_us;
  update_us.reserve(static_cast<std::size_t>(steps));
  std::vector<double> planner_us, control_us;  // Sec. V-G: the planner stage, Table IV's total
  planner_us.reserve(static_cast<std::size_t>(steps));
  control_us.reserve(static_cast<std::size_t>(steps));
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
  double sum_fbf = 0.0, sum_fbm = 0.0, sum_acc = 0.0, sum_am = 0.0;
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
    limits.sample(robot.data(), t + dt, dt);
    const ControllerOutput& co = loop.controller().controller_output();
    planner_us.push_back(co.times.reference + co.times.preview);
    control_us.push_back(co.times.total);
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
      sum_fbf += co.feedback_wrench.head<3>().norm();
      sum_fbm += co.feedback_wrench.tail<3>().norm();
      sum_acc += co.desired_com_acceleration.norm();
      sum_am += inertia.cwiseProduct(co.desired.euler_rate).norm();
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
      why = std::string("'") + gt.first_foreign_geom + "' touched " +
            (gt.first_foreign_self ? "the robot's own '" : "the environment ('") +
            gt.first_foreign_other + (gt.first_foreign_self ? "' (a self contact)" : "')");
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
  res.joint_limits = limits.hits();
  res.realtime_factor = wall > 0.0 ? res.sim_time / wall : 0.0;
  const Vector3d c_end = robot.ground_truth().com;
  res.final_com_error = (c_end - timeline.sample(t0 + res.sim_time).com).norm();
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    res.wrench_rms[li] = wrench_n[li] > 0 ? std::sqrt(wrench_sq[li] / wrench_n[li]) : 0.0;
  }
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    res.grasps_reversed[static_cast<std::size_t>(l)] = loop.grasps_reversed(l);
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
    res.mean_feedback_force = sum_fbf / n;
    res.mean_feedback_moment = sum_fbm / n;
    res.mean_com_acceleration = sum_acc / n;
    res.mean_angular_momentum = sum_am / n;
  }
  const auto update_percentile = [&](double p) {
    return update_us.empty()
               ? 0.0
               : math::percentile(update_us, p, math::PercentileMethod::kNearestIndex);
  };
  res.update_p50 = update_percentile(50.0);
  res.update_p99 = update_percentile(99.0);
  res.update_max = update_us.empty() ? 0.0 : *std::max_element(update_us.begin(), update_us.end());
  res.planner = opt.planner;
  if (!planner_us.empty()) {
    res.planner_p50 = math::percentile(planner_us, 50.0, math::PercentileMethod::kNearestIndex);
    res.planner_max = *std::max_element(planner_us.begin(), planner_us.end());
    for (const double us : planner_us)
      res.planner_total += 1e-6 * us;
    res.control_p50 = math::percentile(control_us, 50.0, math::PercentileMethod::kNearestIndex);
  }
  const MpcReferenceSource* mpc = loop.mpc();
  const MpcPlanner* mpc_planner = loop.mpc_planner();
  if (mpc != nullptr || mpc_planner != nullptr) {
    const std::vector<double>& mt = loop.mpc_update_times();
    res.mpc_updates = mpc != nullptr ? mpc->updates() : mpc_planner->updates();
    res.mpc_failures = mpc != nullptr ? mpc->failures() : mpc_planner->failures();
    res.mpc_max_kkt_error = mpc_planner != nullptr ? mpc_planner->max_kkt_error() : 0.0;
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
