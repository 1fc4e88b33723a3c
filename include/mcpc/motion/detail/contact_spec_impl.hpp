#pragma once
#include "mcpc/motion/contact_spec.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc::motion {
namespace detail {

constexpr double kTwoPi = 6.283185307179586;

// Throws ContactSpecError("ContactSpec.<shown> = <value>: must be <rule> [<unit>]", field):
// `shown` is the field with its index ("vertex_frames[2].position"), `field` the name without
// it, which a file loader maps to its key.
[[noreturn]] MCPC_COLD MCPC_INLINE void fail(const char* field, const std::string& shown,
                                             const std::string& value, const std::string& rule,
                                             const char* unit = nullptr) {
  throw ContactSpecError(param::message("ContactSpec", shown, value, rule, unit), field);
}

[[noreturn]] MCPC_COLD MCPC_INLINE void fail(const char* field, const std::string& value,
                                             const std::string& rule, const char* unit = nullptr) {
  fail(field, field, value, rule, unit);
}

MCPC_INLINE std::string str(double v) { return param::format_value(v); }

MCPC_INLINE std::string str(const Vector3d& v) {
  return "(" + str(v.x()) + ", " + str(v.y()) + ", " + str(v.z()) + ")";
}

MCPC_INLINE std::string vertex(int i, const char* member) {
  return "vertex_frames[" + std::to_string(i) + "]" + member;
}

MCPC_INLINE bool finite(const Vector3d& v) { return v.allFinite(); }

MCPC_INLINE bool is_rotation(const Matrix3d& r) {
  return r.allFinite() && (r.transpose() * r - Matrix3d::Identity()).norm() < 1e-6 &&
         r.determinant() > 0.0;
}

}  // namespace detail
using namespace detail;

MCPC_INLINE Pose ContactSpec::pose_at(double t) const noexcept {
  if (motion.is_static()) return pose;
  const double s = std::sin(kTwoPi * t / motion.period + motion.phase);
  Pose out;
  out.position = pose.position + s * motion.translation_amplitude;
  out.rotation = so3::exp(s * motion.rotation_amplitude) * pose.rotation;
  return out;
}

MCPC_INLINE Vector6d ContactSpec::velocity_at(double t) const noexcept {
  Vector6d v = Vector6d::Zero();
  if (motion.is_static()) return v;
  const double w = kTwoPi / motion.period;
  const double ds = w * std::cos(w * t + motion.phase);
  v.head<3>() = ds * motion.translation_amplitude;
  // R = exp(s a) R0 with a fixed axis: world angular velocity = s' a.
  v.tail<3>() = ds * motion.rotation_amplitude;
  return v;
}

MCPC_INLINE Vector3d ContactSpec::local_centre() const noexcept {
  Vector3d c = Vector3d::Zero();
  if (num_vertices <= 0) return c;
  const int n = num_vertices > kMaxContactVertices ? kMaxContactVertices : num_vertices;
  for (int i = 0; i < n; ++i)
    c += vertex_frames[static_cast<size_t>(i)].position;
  return c / static_cast<double>(n);
}

MCPC_COLD MCPC_INLINE void ContactSpec::validate() const {
  if (!(friction > 0.0) || !std::isfinite(friction)) {
    fail("friction", str(friction), "finite and > 0");
  }
  if (num_vertices < 1 || num_vertices > kMaxContactVertices) {
    fail("num_vertices", std::to_string(num_vertices),
         "in [1, " + std::to_string(kMaxContactVertices) + "] (kMaxContactVertices)");
  }
  if (!is_rotation(pose.rotation)) fail("pose.rotation", "(matrix)", "a rotation");
  if (!finite(pose.position)) fail("pose.position", str(pose.position), "finite", "m");
  if (!(inner_margin >= 0.0) || !std::isfinite(inner_margin)) {
    fail("inner_margin", str(inner_margin), "finite and >= 0", "m");
  }
  for (int i = 0; i < num_vertices; ++i) {
    const Pose& v = vertex_frames[static_cast<size_t>(i)];
    if (!finite(v.position)) {
      fail("vertex_frames.position", vertex(i, ".position"), str(v.position), "finite", "m");
    }
    if (!is_rotation(v.rotation)) {
      fail("vertex_frames.rotation", vertex(i, ".rotation"), "(matrix)", "a rotation");
    }
    if (kind == ContactKind::kSurface && std::abs(v.position.z()) > 1e-9) {
      fail("vertex_frames.position.z", vertex(i, ".position.z"), str(v.position.z()),
           "within 1e-9 of 0 (surface vertices lie in z = 0)", "m");
    }
  }
  if (kind == ContactKind::kSurface) {
    if (num_vertices < 3) {
      fail("num_vertices", std::to_string(num_vertices), ">= 3 for a surface contact");
    }
    // Convex and counter-clockwise: every turn is a left turn and the turns add up to one
    // revolution (excludes star polygons).
    double min_extent = 1e300;
    double turning = 0.0;
    const Vector3d c = local_centre();
    for (int i = 0; i < num_vertices; ++i) {
      const Vector3d& a = vertex_frames[static_cast<size_t>(i)].position;
      const Vector3d& b = vertex_frames[static_cast<size_t>((i + 1) % num_vertices)].position;
      const Vector3d& d = vertex_frames[static_cast<size_t>((i + 2) % num_vertices)].position;
      const Eigen::Vector2d e1 = (b - a).head<2>(), e2 = (d - b).head<2>();
      const double cross = e1.x() * e2.y() - e1.y() * e2.x();
      if (!(cross > 0.0) || e1.norm() < 1e-9) {
        const int k = (i + 1) % num_vertices;
        fail("vertex_frames", vertex(k, ".position"),
             str(vertex_frames[static_cast<size_t>(k)].position),
             "a corner of a convex, counter-clockwise polygon", "m");
      }
      turning += std::atan2(cross, e1.dot(e2));
      const double dist = (e1.x() * (c.y() - a.y()) - e1.y() * (c.x() - a.x())) / e1.norm();
      min_extent = std::min(min_extent, dist);  // centre-to-edge distance
    }
    if (std::abs(turning - kTwoPi) > 1e-6) {
      fail("vertex_frames", "(polygon)", "wound once (not a star polygon)");
    }
    if (inner_margin >= min_extent) {
      fail("inner_margin", str(inner_margin),
           "< the centre-to-edge distance " + str(min_extent) + " (else it leaves no polygon)",
           "m");
    }
  }
  if (!std::isfinite(motion.period) || motion.period < 0.0) {
    fail("motion.period", str(motion.period), "finite and >= 0", "s");
  }
  if (!finite(motion.translation_amplitude) || !finite(motion.rotation_amplitude) ||
      !std::isfinite(motion.phase)) {
    fail("motion", "(amplitudes and phase)", "finite");
  }
  // pose_at() and velocity_at() must stay finite: finite amplitudes of 1e308 overflowed the
  // position (|p| + |A|), the angle of exp() (|A_r|^2) and the velocities (2 pi |A| / period).
  if (!motion.is_static()) {
    const double omega = kTwoPi / motion.period;
    const double a_t = motion.translation_amplitude.norm();
    const double a_r = motion.rotation_amplitude.norm();
    if (!(a_r <= kTwoPi / 2.0)) {
      fail("motion.rotation_amplitude", "motion.rotation_amplitude.norm()", str(a_r),
           "<= pi (180 deg: more is beyond half a turn each way)", "rad");
    }
    if (!std::isfinite(pose.position.norm() + a_t) || !std::isfinite(omega * a_t) ||
        !std::isfinite(omega * a_r)) {
      fail("motion.translation_amplitude", "motion.translation_amplitude.norm()", str(a_t),
           "small enough that the pose and its velocity stay finite with this position and "
           "period",
           "m");
    }
  }
}

MCPC_INLINE ContactSpec make_rectangle_contact(const Pose& pose, double size_x, double size_y,
                                               double friction, double inner_margin,
                                               double centre_x, double centre_y) {
  if (!(size_x > 0.0) || !std::isfinite(size_x)) fail("size_x", str(size_x), "finite and > 0", "m");
  if (!(size_y > 0.0) || !std::isfinite(size_y)) fail("size_y", str(size_y), "finite and > 0", "m");
  ContactSpec c;
  c.kind = ContactKind::kSurface;
  c.pose = pose;
  c.friction = friction;
  c.inner_margin = inner_margin;
  c.num_vertices = 4;
  const double hx = 0.5 * size_x, hy = 0.5 * size_y;
  const double xs[4] = {-hx, hx, hx, -hx};
  const double ys[4] = {-hy, -hy, hy, hy};
  for (size_t i = 0; i < 4; ++i) {
    c.vertex_frames[i].rotation.setIdentity();
    c.vertex_frames[i].position = Vector3d(centre_x + xs[i], centre_y + ys[i], 0.0);
  }
  c.validate();
  return c;
}

MCPC_INLINE ContactSpec make_grasp_contact(const Pose& pose, double radius, double width,
                                           int points_around, double friction) {
  if (!(radius > 0.0) || !std::isfinite(radius)) fail("radius", str(radius), "finite and > 0", "m");
  if (!(width >= 0.0) || !std::isfinite(width)) fail("width", str(width), "finite and >= 0", "m");
  if (points_around < 3 || 2 * points_around > kMaxContactVertices) {
    fail("points_around", std::to_string(points_around), "3 or 4");
  }
  ContactSpec c;
  c.kind = ContactKind::kGrasp;
  c.pose = pose;
  c.friction = friction;
  c.num_vertices = 2 * points_around;
  int k = 0;
  for (int side = 0; side < 2; ++side) {
    const double y = (side == 0 ? -0.5 : 0.5) * width;
    for (int j = 0; j < points_around; ++j) {
      const double angle = kTwoPi * j / points_around;
      Pose& v = c.vertex_frames[static_cast<size_t>(k++)];
      v.rotation = so3::exp(Vector3d(0.0, angle, 0.0));  // z column = the outward normal
      v.position = v.rotation.col(2) * radius + Vector3d(0.0, y, 0.0);
    }
  }
  c.validate();
  return c;
}

}  // namespace mcpc::motion
