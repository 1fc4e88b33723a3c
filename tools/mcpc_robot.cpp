// mcpc-robot: robot descriptions (docs/robots.md) on the command line.
//
//   mcpc-robot check ROBOT.yaml        what mcpc takes from the robot, and whether it holds
//   together mcpc-robot mjcf ROBOT.yaml OUT.xml the generated MuJoCo model (robot only), written to
//   OUT.xml
//
// Exit status: 0 fine, 2 bad input or an inconsistent description (the message names the file,
// line and key).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/control/described_robot.hpp"
#include "mcpc/mujoco/robot_mjcf.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/robot_description.hpp"

namespace {

constexpr const char* kUsage =
    "usage: mcpc-robot check ROBOT.yaml\n"
    "       mcpc-robot mjcf ROBOT.yaml OUT.xml\n"
    "  check  prints the mass, composite inertia, CoM height in the posture, sole sizes, payload\n"
    "         masses below each F/T sensor, hand reach, joints the posture sits on; exit 2 naming\n"
    "         the key on an inconsistency\n"
    "  mjcf   writes the MuJoCo model generated from the URDF and the description\n";

using mcpc::DampingGains;
using mcpc::Matrix3d;
using mcpc::Vector3d;
using mcpc::Vector6d;
using mcpc::robot::DescribedRobot;
using mcpc::robot::RobotModel;

// Joints of the kinematic chain of `frame` that no other limb's chain has (an arm's, a leg's).
std::vector<int> own_chain(const DescribedRobot& r, int limb) {
  const RobotModel& m = r.model();
  std::vector<int> uses(static_cast<std::size_t>(m.num_joints()), 0), mine;
  for (int l = 0; l < mcpc::kNumStandardLimbs; ++l) {
    if (r.end_frame(l).empty()) continue;
    for (int b = m.frame(m.frame_index(r.end_frame(l))).body; b > 0; b = m.body(b).parent) {
      ++uses[static_cast<std::size_t>(b - 1)];
      if (l == limb) mine.push_back(b - 1);
    }
  }
  std::vector<int> own;
  for (int j : mine) {
    if (uses[static_cast<std::size_t>(j)] == 1) own.push_back(j);
  }
  return own;  // from the limb end towards the base
}

int check(const std::string& path) {
  const DescribedRobot r = DescribedRobot::from_file(path);
  const mcpc::robot::RobotDescription& d = r.description();
  const RobotModel& m = r.model();
  mcpc::robot::Kinematics kin(m, false);
  mcpc::robot::Configuration q(m.num_joints());
  q.joints = r.posture();
  kin.update(q);
  const int lf = m.frame_index(r.end_frame(0)), rf = m.frame_index(r.end_frame(1));
  const mcpc::robot::Pose pl = kin.frame_pose(lf), pr = kin.frame_pose(rf);
  const Vector3d feet = 0.5 * (pl.position + pr.position);
  std::printf("robot %s (%s)\n  urdf %s\n", d.name.c_str(), path.c_str(), d.urdf.c_str());
  std::printf("  %d joints (%zu locked), %d bodies, mass %.3f kg (gain rule factor %.4f)\n",
              m.num_joints(), d.locked.size(), m.num_bodies(), m.total_mass(), r.gain_scale());
  const Matrix3d& i = r.composite_inertia();
  std::printf(
      "  composite inertia about the CoM in the posture [kg m^2]:\n"
      "    [%8.3f %8.3f %8.3f]\n    [%8.3f %8.3f %8.3f]\n    [%8.3f %8.3f %8.3f]\n",
      i(0, 0), i(0, 1), i(0, 2), i(1, 0), i(1, 1), i(1, 2), i(2, 0), i(2, 1), i(2, 2));
  const Vector3d pi = r.planner_inertia();
  std::printf(
      "  planner inertia (%.3f, %.3f, %.3f) kg m^2 (%s)\n", pi.x(), pi.y(), pi.z(),
      d.planner_inertia.allFinite() ? "planner.inertia" : "the composite inertia's diagonal");
  {
    // The feet's contact-phase damper (Table II's K_d, by the gain rule unless the file gives it).
    const Vector6d kd = d.foot_contact_kd.allFinite()
                            ? d.foot_contact_kd
                            : Vector6d(r.gain_scale() * DampingGains::contact_phase().kd);
    std::printf(
        "  feet's contact damping K_d (%.0f, %.0f, %.0f) N s/m, (%.1f, %.1f, %.1f) N m s/rad "
        "(%s)\n",
        kd(0), kd(1), kd(2), kd(3), kd(4), kd(5),
        d.foot_contact_kd.allFinite() ? "damping.foot_contact_kd" : "Table II x the gain rule");
  }
  const Vector3d c = kin.com() - feet;
  std::printf(
      "  CoM in the posture: %.4f m above the soles, (%+.4f, %+.4f) m from the feet's "
      "middle\n",
      r.com_height(), c.x(), c.y());
  std::printf(
      "  feet %.4f m apart; motion fit: CoM %.4f m (%+.4f), foot spacing %.4f m, hands "
      "%+.4f m up, %+.4f m out\n",
      std::abs(pl.position.y() - pr.position.y()), r.fit_com_height(),
      r.fit_com_height() - mcpc::robot::kMotionComHeight, r.fit_foot_spacing(),
      r.fit_hand_height_offset(), d.motion_fit.hand_lateral_offset);
  for (int l = 0; l < mcpc::kNumStandardLimbs; ++l) {
    const mcpc::robot::LimbDescription& ld = d.limbs[static_cast<std::size_t>(l)];
    if (!ld.present) continue;
    std::printf("  %s: end frame '%s' on %s", mcpc::limb_name(l), ld.end.name.c_str(),
                ld.end.link.c_str());
    if (!ld.contact.empty()) {
      double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
      for (const Eigen::Vector2d& v : ld.contact) {
        x0 = std::min(x0, v.x());
        x1 = std::max(x1, v.x());
        y0 = std::min(y0, v.y());
        y1 = std::max(y1, v.y());
      }
      std::printf(", contact %.3f x %.3f m (%zu vertices)", x1 - x0, y1 - y0, ld.contact.size());
    }
    std::printf("\n");
    if (ld.ft.present) {
      std::printf("    F/T '%s' on %s: payload %.3f kg [", ld.ft.name.c_str(), ld.ft.link.c_str(),
                  r.payload_mass(l));
      for (std::size_t k = 0; k < r.payload(l).size(); ++k)
        std::printf("%s%s", k ? ", " : "", r.payload(l)[k].c_str());
      std::printf("]\n");
    } else {
      std::printf("    no F/T sensor\n");
    }
    if (ld.grasp.present)
      std::printf("    grasp frame '%s', width %.3f m\n", ld.grasp.name.c_str(), ld.grasp_width);
    if (mcpc::is_hand(l)) {
      const std::vector<int> chain = own_chain(r, l);
      const int f = m.frame_index(ld.end.name);
      const Vector3d p = kin.frame_pose(f).position - feet;
      std::printf(
          "    in the posture at (%+.3f, %+.3f, %.3f) m from the feet's middle (z above the "
          "soles)\n",
          p.x(), p.y(), p.z());
      if (!chain.empty()) {
        // Reach: the farthest the end frame gets from the first joint of its own chain, over
        // random positions of the chain's joints within their limits (fixed seed).
        const int root_joint = chain.back();
        const Vector3d shoulder = kin.body_pose(m.joint(root_joint).body).position;
        std::mt19937 rng(1);
        double reach = 0.0;
        mcpc::robot::Configuration s = q;
        for (int k = 0; k < 20000; ++k) {
          for (int j : chain) {
            const mcpc::robot::Joint& jt = m.joint(j);
            s.joints(j) = std::uniform_real_distribution<double>(
                std::isfinite(jt.lower) ? jt.lower : -M_PI,
                std::isfinite(jt.upper) ? jt.upper : M_PI)(rng);
          }
          kin.update(s);
          reach = std::max(reach, (kin.frame_pose(f).position - shoulder).norm());
        }
        kin.update(q);
        const Vector3d sh = shoulder - feet;
        std::printf("    reach %.3f m from %s at (%+.3f, %+.3f, %.3f) (%zu joints of its own)\n",
                    reach, m.joint(root_joint).name.c_str(), sh.x(), sh.y(), sh.z(), chain.size());
      }
    }
  }
  std::printf("  IMU frame '%s' on %s\n", d.imu.name.c_str(), d.imu.link.c_str());
  int on_limit = 0;
  for (int j = 0; j < m.num_joints(); ++j) {
    const mcpc::robot::Joint& jt = m.joint(j);
    const double v = q.joints(j);
    if (std::abs(v - jt.lower) < 1e-9 || std::abs(v - jt.upper) < 1e-9) {
      if (on_limit++ == 0) std::printf("  joints on a limit in the posture:");
      std::printf(" %s (%.4f)", jt.name.c_str(), v);
    }
  }
  std::printf(on_limit ? "\n" : "  no joint on a limit in the posture\n");
  if (r.has_servos()) {
    std::printf(
        "  servos (kp N m/rad, kd N m s/rad, armature kg m^2, damping N m s/rad; kd dt / armature "
        "at %.4f s):\n",
        d.mujoco.timestep);
    for (int j = 0; j < m.num_joints(); ++j) {
      const DescribedRobot::Servo s = r.servo(j);
      std::printf("    %-16s %9.1f %7.1f %7.3f %6.2f %5.2f\n", m.joint(j).name.c_str(), s.kp, s.kd,
                  s.armature, s.damping,
                  s.armature > 0.0 ? s.kd * d.mujoco.timestep / s.armature : INFINITY);
    }
  }
  // What would not hold together.
  for (const mcpc::robot::Pose* p : {&pl, &pr}) {
    if (p->rotation.col(2).z() < std::cos(1e-3)) {
      r.fail(d.posture_at.empty() ? d.crouch_height_at : d.posture_at.front(),
             "the posture leaves a sole tilted by " +
                 std::to_string(std::acos(std::min(1.0, p->rotation.col(2).z()))) +
                 " rad (the feet must be flat when the base is upright)");
    }
  }
  if (std::abs(pl.position.z() - pr.position.z()) > 1e-3) {
    r.fail(d.posture_at.empty() ? d.crouch_height_at : d.posture_at.front(),
           "the posture puts the soles at different heights (" +
               std::to_string(pl.position.z() - pr.position.z()) + " m)");
  }
  if (!d.limbs[0].contact.empty()) {
    double w = 0.0;
    for (const Eigen::Vector2d& v : d.limbs[0].contact)
      w = std::max(w, std::abs(v.y()));
    if (r.fit_foot_spacing() < 2.0 * w) {
      r.fail(d.motion_fit.at.line > 0 ? d.motion_fit.at : d.limbs[0].contact_at,
             "feet " + std::to_string(r.fit_foot_spacing()) + " m apart overlap with soles " +
                 std::to_string(2.0 * w) + " m wide");
    }
    // The CoM over the support in the posture (else the robot cannot stand in it).
    double x0 = 1e9, x1 = -1e9;
    for (const Eigen::Vector2d& v : d.limbs[0].contact) {
      x0 = std::min(x0, v.x());
      x1 = std::max(x1, v.x());
    }
    const double ymax = std::max(pl.position.y(), pr.position.y()) + w - feet.y();
    const double ymin = std::min(pl.position.y(), pr.position.y()) - w - feet.y();
    if (c.x() < x0 || c.x() > x1 || c.y() < ymin || c.y() > ymax) {
      r.fail(d.posture_at.empty() ? d.limbs[0].end.at : d.posture_at.front(),
             "the posture's CoM lies outside the support of the two soles");
    }
  }
  // The whole-body controller's own checks of the limb frames against the link tree (an F/T
  // frame between the base and its end, payloads distal to it and named once, no shared ends, the
  // IMU on the trunk): a description it would refuse is not consistent.
  {
    mcpc::WholeBodyControllerParams wp;
    mcpc::apply_robot_description(r, wp);
    int driven = 0;  // the leading limbs the description has (the controller drives those)
    while (driven < mcpc::kNumStandardLimbs && d.limbs[static_cast<std::size_t>(driven)].present)
      ++driven;
    wp.controller.damping.num_limbs = driven;
    mcpc::HalLayout layout;
    layout.num_joints = m.num_joints();
    try {
      const mcpc::WholeBodyController wbc(m, layout, wp);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(path + ": " + e.what());
    }
    std::printf("  limb frames fit the link tree (%d limbs)\n", driven);
  }
  if (d.mujoco.model.empty()) {
    const mcpc::sim::RobotMjcf g = mcpc::sim::make_robot_mjcf(r);  // throws at the key
    std::printf("  generated MuJoCo model: %zu bytes\n", g.xml.size());
    for (const std::string& n : g.notes)
      std::printf("    note: %s\n", n.c_str());
  } else {
    std::printf("  MuJoCo model %s\n", d.mujoco.model.c_str());
  }
  std::printf("consistent\n");
  return 0;
}

int mjcf(const std::string& robot, const std::string& out) {
  const mcpc::robot::DescribedRobot r = mcpc::robot::DescribedRobot::from_file(robot);
  const mcpc::sim::RobotMjcf m = mcpc::sim::make_robot_mjcf(r);
  std::ofstream f(out);
  f << m.xml;
  if (!f) {
    std::fprintf(stderr, "mcpc-robot: cannot write %s\n", out.c_str());
    return 2;
  }
  for (const std::string& n : m.notes)
    std::fprintf(stderr, "mcpc-robot: note: %s\n", n.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string cmd = argc > 1 ? argv[1] : "";
  try {
    if (cmd == "mjcf" && argc == 4) return mjcf(argv[2], argv[3]);
    if (cmd == "check" && argc == 3) return check(argv[2]);
    if (cmd == "--help" || cmd == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcpc-robot: %s\n", e.what());
    return 2;
  }
  std::fputs(kUsage, stderr);
  return 2;
}
