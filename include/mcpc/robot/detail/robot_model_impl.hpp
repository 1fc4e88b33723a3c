// RobotModel look-ups and neutral posture (the URDF loading is src/io/urdf_loader.cpp).
#pragma once
#include "mcpc/robot/robot_model.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace mcpc::robot {

namespace detail {
template <class T, class Get>
int find_by_name(const std::vector<T>& v, std::string_view name, Get get) noexcept {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (get(v[i]) == name) return static_cast<int>(i);
  }
  return -1;
}
}  // namespace detail
using namespace detail;

MCPC_INLINE int RobotModel::find_frame(std::string_view name) const noexcept {
  return find_by_name(frames_, name, [](const Frame& f) -> const std::string& { return f.name; });
}
MCPC_INLINE int RobotModel::find_joint(std::string_view name) const noexcept {
  return find_by_name(joints_, name, [](const Joint& j) -> const std::string& { return j.name; });
}
MCPC_INLINE int RobotModel::find_body(std::string_view name) const noexcept {
  return find_by_name(body_names_, name,
                      [](const std::string& s) -> const std::string& { return s; });
}
MCPC_INLINE int RobotModel::find_sensor(std::string_view name) const noexcept {
  return find_by_name(sensors_, name, [](const Sensor& s) -> const std::string& { return s.name; });
}

MCPC_INLINE bool RobotModel::frame_on_chain(int ancestor, int frame) const noexcept {
  if (ancestor < 0 || ancestor >= num_frames() || frame < 0 || frame >= num_frames()) return false;
  // Parents have lower indices than their children: the walk ends at the root (-1) or below
  // `ancestor`.
  for (int f = frame; f >= ancestor; f = frames_[static_cast<std::size_t>(f)].parent) {
    if (f == ancestor) return true;
  }
  return false;
}

MCPC_INLINE int RobotModel::frame_index(std::string_view name) const {
  const int i = find_frame(name);
  if (i < 0) throw std::invalid_argument("RobotModel: unknown frame '" + std::string(name) + "'");
  return i;
}

MCPC_INLINE int RobotModel::joint_index(std::string_view name) const {
  const int i = find_joint(name);
  if (i < 0) throw std::invalid_argument("RobotModel: unknown joint '" + std::string(name) + "'");
  return i;
}

MCPC_INLINE Eigen::VectorXd RobotModel::neutral_joints() const {
  Eigen::VectorXd q(num_joints());
  for (int i = 0; i < num_joints(); ++i) {
    const Joint& j = joints_[static_cast<std::size_t>(i)];
    q(i) = std::min(std::max(0.0, j.lower), j.upper);
  }
  return q;
}

MCPC_INLINE Configuration RobotModel::neutral_configuration() const {
  Configuration c(num_joints());
  c.joints = neutral_joints();
  return c;
}

}  // namespace mcpc::robot
