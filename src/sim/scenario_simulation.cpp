#include "mcpc/sim/scenario_simulation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "mcpc/config/params.hpp"
#include "mcpc/contact/contact_set.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/control/motion_input.hpp"
#include "mcpc/hal/validator.hpp"
#include "mcpc/math/stats.hpp"
#include "mcpc/sim/centroidal_plant_robot.hpp"

namespace mcpc::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double cross2(const Vector3d& o, const Vector3d& a, const Vector3d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

std::array<double, 7> stages(const StageTimes& t) {
  return {t.reference, t.preview, t.projection, t.distribution, t.feedback, t.damping, t.total};
}

StageTimes from_stages(const std::array<double, 7>& a) {
  StageTimes t;
  t.reference = a[0];
  t.preview = a[1];
  t.projection = a[2];
  t.distribution = a[3];
  t.feedback = a[4];
  t.damping = a[5];
  t.total = a[6];
  return t;
}

// A running maximum that NaN sticks to (std::max(m, NaN) is m: a NaN sample vanished).
void max_keeping_nan(double& m, double v) {
  if (std::isnan(m)) return;
  if (std::isnan(v) || v > m) m = v;
}

}  // namespace

double relative_cone_distance(const contact::Contact& c, const Vector6d& local,
                              contact::NnlsSolver& solver) noexcept {
  if (!local.allFinite()) return kNaN;
  return c.cone_distance(local, solver) / std::max(1.0, local.norm());
}

Vector3d zmp_on_plane(const Vector6d& w, const Vector3d& point, double height) noexcept {
  const Vector3d f = w.head<3>(), n = w.tail<3>();
  if (!(f.z() > 1e-9)) return Vector3d::Constant(kNaN);
  // n_p = n + (point - p) x f with d = point - p, d_z = point_z - height; n_p,x = n_p,y = 0.
  const double dz = point.z() - height;
  const double dy = (dz * f.y() - n.x()) / f.z();
  const double dx = (n.y() + dz * f.x()) / f.z();
  return Vector3d(point.x() - dx, point.y() - dy, height);
}

double signed_distance_to_hull(const std::vector<Vector3d>& points, const Vector3d& p) {
  if (points.size() < 3 || !p.allFinite()) return kNaN;
  std::vector<Vector3d> pts = points;
  std::sort(pts.begin(), pts.end(), [](const Vector3d& a, const Vector3d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  // Andrew's monotone chain, counter-clockwise.
  std::vector<Vector3d> hull(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 2], hull[k - 1], pts[i]) <= 0.0)
      --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, lower = k + 1; i > 0; --i) {
    while (k >= lower && cross2(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0.0)
      --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  if (hull.size() < 3) return kNaN;
  // Inside: the smallest distance to an edge line (exact). Outside: the largest violation, a
  // lower bound of the distance, negative.
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vector3d& a = hull[i];
    const Vector3d& b = hull[(i + 1) % hull.size()];
    const double len = std::hypot(b.x() - a.x(), b.y() - a.y());
    d = std::min(d, cross2(a, b, p) / len);
  }
  return d;
}

ScenarioOptions paper_scenario_options(const motion::Motion& motion) {
  ScenarioOptions opt;
  apply_controller_settings(motion.controller, opt.controller);
  if (opt.controller.feedback.kp.tail<3>().isZero()) {
    const CentroidalFeedbackParams ladder = CentroidalFeedbackParams::ladder();
    opt.controller.feedback.kp.tail<3>() = ladder.kp.tail<3>();
    opt.controller.feedback.kd.tail<3>() = ladder.kd.tail<3>();
  }
  return opt;
}

void ScenarioOptions::validate() const {
  constexpr const char* kOwner = "ScenarioOptions";
  param::in_closed(kOwner, "extra_time", extra_time, 0.0, kMaxExtraTime, "s");
  param::require(std::isfinite(push_time), kOwner, "push_time", push_time, "finite (< 0: no push)",
                 "s");
  param::all_finite(kOwner, "push", push, "m/s");
}

ScenarioResult run_scenario(const motion::Motion& motion, const ScenarioOptions& opt) {
  opt.validate();
  const motion::ContactSequence& seq = motion.sequence;
  const motion::ReferenceTimeline timeline = motion.make_timeline();
  const motion::TimelineReference refs(timeline);
  const bool trajectory_only = opt.trajectory_only || motion.centroidal_only;

  // Every contact of the motion, converted once.
  std::unordered_map<const motion::ContactSpec*, contact::Contact> contacts_of;
  for (int l = 0; l < kMaxLimbs; ++l) {
    for (const motion::LimbPhase& ph : seq.phases(l)) {
      if (ph.kind == motion::PhaseKind::kContact)
        contacts_of[&ph.contact] = to_contact(ph.contact, l);
    }
  }

  Controller controller(opt.controller);
  // The plant is driven through the hardware interface, as a robot driver would be: sensors are
  // read and validated every cycle, F/T readings converted to the limb-end frames, wrench
  // commands written back.
  CentroidalPlantRobot robot(opt.plant);
  CentroidalPlant& plant = robot.plant();
  SensorValidator validator(robot.layout());
  SensorReadings sensors(robot.layout());
  std::array<LimbWrenchCommand, kMaxLimbs> commands{};
  const double dt = opt.controller.planner.control_dt;
  const double t0 = seq.start_time();
  const Vector3d zero = Vector3d::Zero();
  const CentroidalReference r0 = timeline.sample(t0);
  const CentroidalState init = CentroidalState::from_euler(r0.com, zero, r0.euler, zero);
  plant.reset(init);
  controller.reset(init, t0);
  CentroidalState tracked = init;  // trajectory-only: perfect tracking of r^d

  contact::ContactSet set(kMaxLimbs);
  contact::NnlsSolver cone_solver(contact::NnlsParams{6, 256, 0});
  ControllerInput in;
  in.contacts = &set;
  const double mg = opt.controller.planner.mass * kGravity;

  ScenarioResult res;
  res.name = motion.name;
  res.min_zmp_projected_margin = std::numeric_limits<double>::infinity();
  res.min_zmp_planned_margin = std::numeric_limits<double>::infinity();
  const int steps = static_cast<int>(std::ceil((seq.end_time() + opt.extra_time - t0) / dt));
  res.log.reserve(static_cast<std::size_t>(steps));
  std::array<std::vector<double>, 7> times;
  bool pushed = false;
  std::vector<Vector3d> hull_margin, hull_full;
  for (int k = 0; k < steps; ++k) {
    const double t = t0 + k * dt;
    const motion::ContactSet active = seq.contacts_at(t);
    set.clear();
    for (int i = 0; i < active.count; ++i) {
      const motion::ActiveContact& ac = active.contacts[static_cast<std::size_t>(i)];
      contact::Contact c = contacts_of.at(ac.spec);
      c.set_pose(ac.pose.rotation, ac.pose.position);
      set.add(c);
    }
    if (!trajectory_only && opt.push_time >= 0.0 && !pushed && t >= opt.push_time) {
      plant.apply_velocity_change(opt.push);
      pushed = true;
    }
    if (!trajectory_only) {
      robot.read(sensors);
      if (!validator.check(sensors).ok()) ++res.sensor_faults;
    }
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li_index = static_cast<std::size_t>(l);
      const motion::LimbTarget target = seq.limb_target(l, t);
      ControllerLimbInput& li = in.limbs[li_index];
      li.desired_position = target.sample.pose.position;
      li.desired_rotation = target.sample.pose.rotation;
      li.measured_wrench =
          trajectory_only
              ? Vector6d::Zero()
              : ft_to_limb_frame(sensors.ft[li_index], robot.layout().ft_placement[li_index]);
    }
    in.actual = trajectory_only ? tracked : robot.estimated_state();
    const ControllerOutput& out = controller.update(in, refs);

    ScenarioSample s;
    s.t = out.time;
    s.status = out.status;
    if (out.status != ControllerStatus::kOk) ++res.not_ok;
    if (trajectory_only) {
      tracked = out.desired;
    } else {
      for (int l = 0; l < kNumStandardLimbs; ++l) {
        const contact::Contact* c = set.find(l);
        LimbWrenchCommand& cmd = commands[static_cast<std::size_t>(l)];
        cmd = LimbWrenchCommand{};
        if (c != nullptr) {  // w_l^d has its moment about p^d
          cmd.active = true;
          cmd.point = in.limbs[static_cast<std::size_t>(l)].desired_position;
          cmd.rotation = in.limbs[static_cast<std::size_t>(l)].desired_rotation;
          cmd.wrench = out.limbs[static_cast<std::size_t>(l)].desired_wrench_world;
        }
      }
      robot.write_limb_wrenches(commands);
      plant.step(dt);
      for (int i = 0; i < set.size(); ++i) {
        const contact::Contact& c = set[i];
        const Vector6d applied = shift_moment(plant.applied_wrench(c.limb()),
                                              plant.command(c.limb()).point, c.position());
        max_keeping_nan(res.max_cone_distance_rel,
                        relative_cone_distance(c, c.world_to_local(applied), cone_solver));
      }
    }
    const CentroidalState actual = trajectory_only ? tracked : plant.true_state();
    const CentroidalReference ref = timeline.sample(out.time);
    s.com_ref = ref.com;
    s.euler_ref = ref.euler;
    s.com_planned = out.planned.com;
    s.euler_planned = out.planned.euler;
    s.com_desired = out.desired.com;
    s.com_actual = actual.com;
    s.euler_actual = actual.euler;
    s.planned_wrench = out.planned_wrench;
    s.projected_wrench = out.projected_wrench;
    s.desired_wrench = out.desired_wrench;
    s.contact_mask = active.mask;
    max_keeping_nan(res.max_tracking_error, (actual.com - out.desired.com).norm());

    // ZMPs on the feet's plane when the feet in contact are horizontal and coplanar.
    hull_margin.clear();
    hull_full.clear();
    double height = 0.0;
    int feet = 0;
    bool planar = true;
    for (int i = 0; i < active.count; ++i) {
      const motion::ActiveContact& ac = active.contacts[static_cast<std::size_t>(i)];
      if (!is_foot(ac.limb)) continue;
      const contact::Contact& c = *set.find(ac.limb);
      planar = planar && ac.spec->kind == motion::ContactKind::kSurface &&
               c.rotation()(2, 2) > 1.0 - 1e-9 &&
               (feet == 0 || std::abs(c.position().z() - height / feet) < 1e-6);
      height += c.position().z();
      ++feet;
      for (int j = 0; j < c.num_vertices(); ++j) {
        hull_margin.push_back(c.rotation() * c.vertex(j) + c.position());
      }
      for (int j = 0; j < ac.spec->num_vertices; ++j) {
        hull_full.push_back(
            ac.pose.act(ac.spec->vertex_frames[static_cast<std::size_t>(j)].position));
      }
    }
    Vector6d w = out.planned_wrench;
    w(2) += mg;
    Vector6d wp = out.projected_wrench;
    wp(2) += mg;
    Vector6d wd = out.distributed_wrench;
    wd(2) += mg;
    const Vector3d dist_point =
        opt.controller.distribute_about_actual_com ? in.actual.com : out.desired.com;
    Vector6d wa = Vector6d::Zero();
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      s.limb_desired[li] = out.limbs[li].desired_wrench_local;
      if (!trajectory_only && set.find(l) != nullptr) {
        s.limb_actual[li] = plant.measured_wrench(l);
        wa += shift_moment(plant.applied_wrench(l), plant.command(l).point, actual.com);
      }
    }
    if (feet > 0 && planar) {
      height /= feet;
      s.zmp_planned = zmp_on_plane(w, out.planned.com, height);
      s.zmp_projected = zmp_on_plane(wp, out.planned.com, height);
      s.zmp_desired = zmp_on_plane(wd, dist_point, height);
      s.zmp_actual = trajectory_only ? s.zmp_desired : zmp_on_plane(wa, actual.com, height);
      s.zmp_projected_margin = signed_distance_to_hull(hull_margin, s.zmp_projected);
      s.zmp_planned_margin = signed_distance_to_hull(hull_full, s.zmp_planned);
      if (active.count == feet) {  // feet only: the ZMP must be inside their polygon
        res.min_zmp_projected_margin =
            std::min(res.min_zmp_projected_margin, s.zmp_projected_margin);
        res.min_zmp_planned_margin = std::min(res.min_zmp_planned_margin, s.zmp_planned_margin);
      }
    } else {
      s.zmp_planned = s.zmp_projected = s.zmp_desired = s.zmp_actual = Vector3d::Constant(kNaN);
      s.zmp_projected_margin = s.zmp_planned_margin = kNaN;
    }
    s.times = out.times;
    const std::array<double, 7> tv = stages(out.times);
    for (std::size_t i = 0; i < 7; ++i)
      times[i].push_back(tv[i]);
    res.log.push_back(s);
    ++res.steps;
  }
  if (!res.log.empty()) {
    const ScenarioSample& last = res.log.back();
    res.final_reference_error = (last.com_actual - last.com_ref).norm();
  }
  std::array<double, 7> med{}, mx{};
  for (std::size_t i = 0; i < 7; ++i) {
    med[i] = times[i].empty() ? 0.0 : math::median(times[i]);
    mx[i] = times[i].empty() ? 0.0 : *std::max_element(times[i].begin(), times[i].end());
  }
  res.median_times = from_stages(med);
  res.max_times = from_stages(mx);
  return res;
}

void write_csv(const ScenarioResult& r, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << "t";
  auto xyz = [&f](const char* name) { f << ',' << name << "_x," << name << "_y," << name << "_z"; };
  auto w6 = [&f](const std::string& name) {
    for (const char* c : {"fx", "fy", "fz", "nx", "ny", "nz"})
      f << ',' << name << '_' << c;
  };
  for (const char* n : {"com_ref", "com_planned", "com_desired", "com_actual", "euler_ref",
                        "euler_planned", "euler_actual"}) {
    xyz(n);
  }
  w6("planned");
  w6("projected");
  w6("desired");
  for (const char* n : {"zmp_planned", "zmp_projected", "zmp_desired", "zmp_actual"})
    xyz(n);
  f << ",zmp_projected_margin,zmp_planned_margin,contact_mask";
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    w6(std::string(limb_name(l)) + "_desired");
    w6(std::string(limb_name(l)) + "_actual");
  }
  f << ",t_reference,t_preview,t_projection,t_distribution,t_feedback,t_damping,t_total,status\n";
  char buf[64];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.6g", v);
    f << buf;
  };
  for (const ScenarioSample& s : r.log) {
    std::snprintf(buf, sizeof buf, "%.4f", s.t);
    f << buf;
    for (const Vector3d* v : {&s.com_ref, &s.com_planned, &s.com_desired, &s.com_actual,
                              &s.euler_ref, &s.euler_planned, &s.euler_actual}) {
      for (int i = 0; i < 3; ++i)
        num((*v)(i));
    }
    for (const Vector6d* v : {&s.planned_wrench, &s.projected_wrench, &s.desired_wrench}) {
      for (int i = 0; i < 6; ++i)
        num((*v)(i));
    }
    for (const Vector3d* v : {&s.zmp_planned, &s.zmp_projected, &s.zmp_desired, &s.zmp_actual}) {
      for (int i = 0; i < 3; ++i)
        num((*v)(i));
    }
    num(s.zmp_projected_margin);
    num(s.zmp_planned_margin);
    num(static_cast<double>(s.contact_mask));
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      for (int i = 0; i < 6; ++i)
        num(s.limb_desired[static_cast<std::size_t>(l)](i));
      for (int i = 0; i < 6; ++i)
        num(s.limb_actual[static_cast<std::size_t>(l)](i));
    }
    for (double v : stages(s.times))
      num(v);
    num(static_cast<double>(static_cast<int>(s.status)));
    f << '\n';
  }
  if (!f) throw std::runtime_error("error writing " + path);
}

void print_timing_table(const ScenarioResult& r) {
  const StageTimes& m = r.median_times;
  const StageTimes& x = r.max_times;
  std::printf("%s: computation time per control cycle [us] (Table IV style), %d cycles\n",
              r.name.c_str(), r.steps);
  std::printf("  %-28s %9s %9s\n", "stage", "median", "max");
  const char* names[7] = {"calculate reference",    "preview control",
                          "project planned wrench", "distribute desired wrench",
                          "feedback + r^d",         "damping control",
                          "total control"};
  const std::array<double, 7> mv = stages(m), xv = stages(x);
  for (std::size_t i = 0; i < 7; ++i) {
    std::printf("  %-28s %9.2f %9.2f\n", names[i], mv[i], xv[i]);
  }
}

}  // namespace mcpc::sim
