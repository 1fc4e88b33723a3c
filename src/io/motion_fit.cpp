// Motions fitted to a robot's size (mcpc/motion/motion_fit.hpp).
#include "mcpc/motion/motion_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mcpc::motion {
namespace {

struct Rect {
  double x0, x1, y0, y1;
};

Rect bounds(const std::vector<Eigen::Vector2d>& p) {
  Rect r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
         std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const Eigen::Vector2d& v : p) {
    r.x0 = std::min(r.x0, v.x());
    r.x1 = std::max(r.x1, v.x());
    r.y0 = std::min(r.y0, v.y());
    r.y1 = std::max(r.y1, v.y());
  }
  return r;
}

// The contact's polygon equals the centred reference sole (any vertex order).
bool is_reference_sole(const ContactSpec& c, double hx, double hy) {
  if (c.num_vertices != 4) return false;
  for (int k = 0; k < 4; ++k) {
    const Vector3d& v = c.vertex_frames[static_cast<std::size_t>(k)].position;
    if (std::abs(std::abs(v.x()) - hx) > 1e-9 || std::abs(std::abs(v.y()) - hy) > 1e-9) {
      return false;
    }
  }
  return true;
}

// The motion's own frame: origin between the feet where the motion starts, x along their mean
// heading (the soles' x axes projected on the ground), z up. Fitting in it makes the fit
// independent of where the motion is in the world: fit(turn(m)) == turn(fit(m)).
struct StanceFrame {
  Vector3d origin = Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // world <- stance, a turn about z

  Vector3d to_local(const Vector3d& w) const { return rotation.transpose() * (w - origin); }
  Vector3d to_world(const Vector3d& l) const { return rotation * l + origin; }
};

StanceFrame stance_frame(const Motion& m) {
  // The feet's first contacts (the initial stance: every paper motion starts on both feet).
  Vector3d sum = Vector3d::Zero();
  Eigen::Vector2d heading = Eigen::Vector2d::Zero();
  int n = 0;
  for (int limb = 0; limb < kMaxLimbs; ++limb) {
    if (!is_foot(limb)) continue;
    for (const LimbPhase& p : m.sequence.phases(limb)) {
      if (p.kind != PhaseKind::kContact) continue;
      sum += p.contact.pose.position;
      heading += p.contact.pose.rotation.col(0).head<2>();
      ++n;
      break;
    }
  }
  StanceFrame f;
  if (n == 0) return f;  // no foot ever in contact: the world's frame
  f.origin = sum / n;
  if (heading.norm() > 1e-9) {
    const double yaw = std::atan2(heading.y(), heading.x());
    f.rotation = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  }
  return f;
}

ContactSpec fit_foot(const ContactSpec& in, const MotionFit& fit, const StanceFrame& s) {
  ContactSpec c = in;
  Vector3d local = s.to_local(c.pose.position);
  local.y() *= fit.foot_y_scale;
  c.pose.position = s.to_world(local);
  if (fit.sole.empty() || c.kind != ContactKind::kSurface) return c;
  const double hx = 0.5 * fit.reference_sole_length, hy = 0.5 * fit.reference_sole_width;
  const Rect robot = bounds(fit.sole);
  if (is_reference_sole(in, hx, hy)) {
    c.num_vertices = static_cast<int>(fit.sole.size());
    for (std::size_t k = 0; k < fit.sole.size(); ++k) {
      c.vertex_frames[k] = robot::Pose{};
      c.vertex_frames[k].position = Vector3d(fit.sole[k].x(), fit.sole[k].y(), 0.0);
    }
    return c;
  }
  // A part of the sole: against the same edge along x (front half: the toe), spanning the same
  // share of the width; the polygon stays in the world and the sole frame moves.
  double cx = 0.0;
  for (int k = 0; k < in.num_vertices; ++k)
    cx += in.vertex_frames[static_cast<std::size_t>(k)].position.x() / in.num_vertices;
  const double dx = cx >= 0.0 ? robot.x1 - hx : robot.x0 + hx;
  const double ky = (robot.y1 - robot.y0) / (2.0 * hy);
  for (int k = 0; k < in.num_vertices; ++k) {
    Vector3d& v = c.vertex_frames[static_cast<std::size_t>(k)].position;
    v.x() += dx;
    v.y() = robot.y0 + (v.y() + hy) * ky;
  }
  c.pose.position -= c.pose.rotation * Vector3d(dx, 0.0, 0.0);
  return c;
}

ContactSpec fit_hand(const ContactSpec& in, const MotionFit& fit, const StanceFrame& s) {
  ContactSpec c = in;
  Vector3d local = s.to_local(c.pose.position);
  const bool grasp = c.kind == ContactKind::kGrasp;
  local.z() += grasp ? fit.grasp_z_offset : fit.hand_z_offset;
  local.x() += grasp ? fit.grasp_x_offset : fit.hand_x_offset;
  // Away from the motion's middle plane (a negative offset: toward it); a hand on it (within
  // rounding of a turned motion) stays.
  const double out = grasp ? fit.grasp_y_offset : fit.hand_y_offset;
  if (std::abs(local.y()) > 1e-9) local.y() += local.y() > 0.0 ? out : -out;
  c.pose.position = s.to_world(local);
  return c;
}

}  // namespace

bool MotionFit::identity() const noexcept {
  if (com_offset != 0.0 || foot_y_scale != 1.0 || hand_z_offset != 0.0 || hand_y_offset != 0.0 ||
      hand_x_offset != 0.0 || grasp_z_offset != 0.0 || grasp_y_offset != 0.0 ||
      grasp_x_offset != 0.0) {
    return false;
  }
  for (bool r : reverse_grasps) {
    if (r) return false;
  }
  if (sole.empty()) return true;
  const double hx = 0.5 * reference_sole_length, hy = 0.5 * reference_sole_width;
  if (sole.size() != 4) return false;
  for (const Eigen::Vector2d& v : sole) {
    if (std::abs(v.x()) != hx || std::abs(v.y()) != hy) return false;
  }
  return true;
}

Motion fit_motion(const Motion& motion, const MotionFit& fit) {
  if (fit.identity()) return motion;
  Motion out;
  out.name = motion.name;
  out.description = motion.description;
  out.centroidal_only = motion.centroidal_only;
  out.controller = motion.controller;
  out.reference = motion.reference;
  out.reference.vertical_offset += fit.com_offset;
  const StanceFrame stance = stance_frame(motion);
  for (int limb = 0; limb < kMaxLimbs; ++limb) {
    for (const LimbPhase& p : motion.sequence.phases(limb)) {
      if (p.kind == PhaseKind::kContact) {
        ContactSpec c = is_foot(limb)   ? fit_foot(p.contact, fit, stance)
                        : is_hand(limb) ? fit_hand(p.contact, fit, stance)
                                        : p.contact;
        if (c.kind == ContactKind::kGrasp && fit.reverse_grasps[static_cast<std::size_t>(limb)]) {
          c.pose.rotation.col(0) = -c.pose.rotation.col(0);  // half a turn about z
          c.pose.rotation.col(1) = -c.pose.rotation.col(1);
        }
        out.sequence.add_contact_phase(limb, p.start, p.end, c);
      } else if (p.kind == PhaseKind::kSwing) {
        out.sequence.add_swing_phase(limb, p.start, p.end, p.swing);
      }
    }
  }
  try {
    out.sequence.finalize();
    out.reference.validate();
  } catch (const std::invalid_argument& e) {
    throw MotionFileError(motion.name + ": fitted to the robot: " + e.what(), 0, "");
  }
  return out;
}

}  // namespace mcpc::motion
