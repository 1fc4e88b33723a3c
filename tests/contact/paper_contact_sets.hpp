// The contact sets of the paper's motions (A), (B), (C) (Fig. 4, Table IV), shared by the tests
// and tests/bench/bench_contact.cpp. Geometry is HRP-5P-like; mu = 0.6 everywhere (Fig. 4).
#pragma once

#include <cmath>
#include <vector>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc::contact::scenes {

inline constexpr double kMu = 0.6;
inline constexpr double kRobotMass = 100.0;  // [kg]

inline std::vector<Vector3d> rectangle(double x0, double x1, double y0, double y1) {
  return {Vector3d(x0, y0, 0.0), Vector3d(x1, y0, 0.0), Vector3d(x1, y1, 0.0),
          Vector3d(x0, y1, 0.0)};
}

/// Flat sole 0.24 m x 0.13 m centred on the ankle projection.
inline Contact sole(LimbId limb) {
  SurfaceContactParams p;
  p.limb = limb;
  p.vertices = rectangle(-0.10, 0.14, -0.065, 0.065);
  p.friction = kMu;
  return Contact::surface(p);
}

/// Palm pressed on a surface, 0.08 m x 0.06 m.
inline Contact palm(LimbId limb) {
  SurfaceContactParams p;
  p.limb = limb;
  p.vertices = rectangle(-0.04, 0.04, -0.03, 0.03);
  p.friction = kMu;
  return Contact::surface(p);
}

/// Toe on a ladder rung 75 mm deep: only the front 75 mm of the sole is supported.
inline Contact toe_on_rung(LimbId limb) {
  SurfaceContactParams p;
  p.limb = limb;
  p.vertices = rectangle(-0.0375, 0.0375, -0.065, 0.065);
  p.friction = kMu;
  return Contact::surface(p);
}

/// Hand grasping a rung of radius 20 mm along the contact frame's y axis: pyramids at the top,
/// front, bottom and back of the rung, at two lateral positions; each normal points from the rung
/// axis to the hand, so opposite pyramids face each other and the hand can pull.
inline Contact rung_grasp(LimbId limb) {
  GraspContactParams p;
  p.limb = limb;
  p.friction = kMu;
  const double radius = 0.02;
  for (const double y : {-0.04, 0.04}) {
    for (int k = 0; k < 4; ++k) {
      const double t = k * 0.5 * 3.14159265358979323846;  // angle about the rung (y) axis
      GraspVertex v;
      const Vector3d normal(std::sin(t), 0.0, std::cos(t));  // top, front, bottom, back
      v.position = Vector3d(0.0, y, 0.0) + radius * normal;
      // Pyramid frame: z = normal, y = rung axis.
      v.rotation.col(2) = normal;
      v.rotation.col(1) = Vector3d::UnitY();
      v.rotation.col(0) = v.rotation.col(1).cross(v.rotation.col(2));
      p.vertices.push_back(v);
    }
  }
  return Contact::grasp(p);
}

struct PaperScene {
  ContactSet contacts{8};
  Vector3d com = Vector3d::Zero();  ///< nominal CoM [m]
};

/// (A) two feet (one on a 25 degree scaffold board) + one hand flat on a vertical wall.
inline PaperScene scene_a() {
  PaperScene s;
  Contact lf = sole(to_index(Limb::kLeftFoot));
  lf.set_pose(so3::from_euler_zyx(Vector3d(0.0, -25.0 * 3.14159265358979323846 / 180.0, 0.0)),
              Vector3d(0.25, 0.1, 0.1));
  Contact rf = sole(to_index(Limb::kRightFoot));
  rf.set_pose(Matrix3d::Identity(), Vector3d(0.0, -0.1, 0.0));
  Contact lh =
      palm(to_index(Limb::kLeftHand));  // wall at y = 0.5, normal -y (pushes the robot to -y)
  lh.set_pose(so3::from_euler_zyx(Vector3d(3.14159265358979323846 / 2.0, 0.0, 0.0)),
              Vector3d(0.1, 0.5, 1.1));
  s.contacts.add(lf);
  s.contacts.add(rf);
  s.contacts.add(lh);
  s.com = Vector3d(0.1, 0.1, 0.85);
  return s;
}

/// (B) two feet on stairs (150 mm steps) + two hands on the handrails.
inline PaperScene scene_b() {
  PaperScene s;
  Contact lf = sole(to_index(Limb::kLeftFoot));
  lf.set_pose(Matrix3d::Identity(), Vector3d(0.3, 0.1, 0.15));
  Contact rf = sole(to_index(Limb::kRightFoot));
  rf.set_pose(Matrix3d::Identity(), Vector3d(0.0, -0.1, 0.0));
  Contact lh = palm(to_index(Limb::kLeftHand));
  lh.set_pose(Matrix3d::Identity(), Vector3d(0.25, 0.35, 0.95));
  Contact rh = palm(to_index(Limb::kRightHand));
  rh.set_pose(Matrix3d::Identity(), Vector3d(0.1, -0.35, 0.85));
  s.contacts.add(lf);
  s.contacts.add(rf);
  s.contacts.add(lh);
  s.contacts.add(rh);
  s.com = Vector3d(0.12, 0.0, 0.95);
  return s;
}

/// (C) vertical ladder, 200 mm rungs: toes on two rungs + both hands grasping rungs.
inline PaperScene scene_c() {
  PaperScene s;
  Contact lf = toe_on_rung(to_index(Limb::kLeftFoot));
  lf.set_pose(Matrix3d::Identity(), Vector3d(0.0, 0.12, 0.4));
  Contact rf = toe_on_rung(to_index(Limb::kRightFoot));
  rf.set_pose(Matrix3d::Identity(), Vector3d(0.0, -0.12, 0.2));
  Contact lh = rung_grasp(to_index(Limb::kLeftHand));
  lh.set_pose(Matrix3d::Identity(), Vector3d(0.0, 0.2, 1.6));
  Contact rh = rung_grasp(to_index(Limb::kRightHand));
  rh.set_pose(Matrix3d::Identity(), Vector3d(0.0, -0.2, 1.4));
  s.contacts.add(lf);
  s.contacts.add(rf);
  s.contacts.add(lh);
  s.contacts.add(rh);
  s.com = Vector3d(-0.3, 0.0, 1.0);  // 0.4 m behind the ladder, 0.1 m forward offset
  return s;
}

/// Gravity-compensating wrench about the CoM plus a disturbance [N, Nm].
inline Vector6d support_wrench(const Vector3d& accel, const Vector3d& moment) {
  Vector6d w;
  w << kRobotMass * (accel + gravity_up()), moment;
  return w;
}

}  // namespace mcpc::contact::scenes
