#include "mcpc/mujoco/joint_limits.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mcpc::sim {

JointLimitMonitor::JointLimitMonitor(const mjModel_* model,
                                     const std::vector<std::string>& joints) {
  if (model == nullptr) throw std::invalid_argument("JointLimitMonitor: no model");
  watch_.reserve(joints.size());
  for (const std::string& name : joints) {
    const int j = mj_name2id(model, mjOBJ_JOINT, name.c_str());
    if (j < 0) {
      throw std::invalid_argument("JointLimitMonitor: the model has no joint '" + name + "'");
    }
    if (model->jnt_type[j] != mjJNT_HINGE && model->jnt_type[j] != mjJNT_SLIDE) {
      throw std::invalid_argument("JointLimitMonitor: joint '" + name +
                                  "' is not a hinge or slide joint");
    }
    Watch w;
    w.hits.joint = name;
    w.qpos = model->jnt_qposadr[j];
    constexpr double kInf = std::numeric_limits<double>::infinity();
    w.lower = model->jnt_limited[j] ? model->jnt_range[2 * j] : -kInf;
    w.upper = model->jnt_limited[j] ? model->jnt_range[2 * j + 1] : kInf;
    const int a = mj_name2id(model, mjOBJ_ACTUATOR, name.c_str());
    if (a >= 0 && model->actuator_forcelimited[a]) {
      w.actuator = a;
      w.force_lower = model->actuator_forcerange[2 * a];
      w.force_upper = model->actuator_forcerange[2 * a + 1];
    }
    watch_.push_back(w);
  }
}

namespace {
void count(LimitStretch& s, double& run, bool at, double t, double dt) noexcept {
  if (!at) {
    run = 0.0;
    return;
  }
  if (s.cycles++ == 0) s.first_time = t;
  run += dt;
  s.longest = std::max(s.longest, run);
}
}  // namespace

void JointLimitMonitor::sample(const mjData_* data, double t, double dt) noexcept {
  for (Watch& w : watch_) {
    const double q = data->qpos[w.qpos];
    const int bound = q <= w.lower + kRangeMargin ? -1 : q >= w.upper - kRangeMargin ? 1 : 0;
    if (bound != 0 && w.hits.range_bound == 0) w.hits.range_bound = bound;
    count(w.hits.range, w.range_run, bound != 0, t, dt);
    if (w.actuator < 0) continue;
    // MuJoCo clamps the actuator force to the range: saturated is on the bound (to rounding).
    const double f = data->actuator_force[w.actuator];
    double ratio = 0.0;
    if (f > 0.0 && w.force_upper > 0.0) ratio = f / w.force_upper;
    if (f < 0.0 && w.force_lower < 0.0) ratio = f / w.force_lower;
    // A NaN force is no saturation but must not vanish from the peak: it becomes the peak.
    if (!(ratio <= w.hits.peak_torque_ratio)) w.hits.peak_torque_ratio = ratio;
    count(w.hits.torque, w.torque_run, ratio >= 1.0 - 1e-9, t, dt);
  }
}

std::vector<JointLimitHits> JointLimitMonitor::hits(std::size_t max) const {
  std::vector<JointLimitHits> out;
  for (const Watch& w : watch_) {
    if (w.hits.torque.cycles > 0 || w.hits.range.cycles > 0) out.push_back(w.hits);
  }
  std::stable_sort(out.begin(), out.end(), [](const JointLimitHits& a, const JointLimitHits& b) {
    if (a.torque.longest != b.torque.longest) return a.torque.longest > b.torque.longest;
    return a.range.longest > b.range.longest;
  });
  if (out.size() > max) out.resize(max);
  return out;
}

}  // namespace mcpc::sim
