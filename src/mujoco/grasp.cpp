#include "mcpc/mujoco/grasp.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "mcpc/config/params.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/mujoco/scene.hpp"

namespace mcpc::sim {

namespace {

Vector3d vec3(const mjtNum* v) { return Vector3d(v[0], v[1], v[2]); }

Matrix3d mat3(const mjtNum* m) {
  Matrix3d r;
  r << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return r;
}

}  // namespace

void GraspOptions::validate() const {
  param::positive("GraspOptions", "capture_distance", capture_distance, "m");
  param::positive("GraspOptions", "capture_angle", capture_angle, "rad");
  param::positive("GraspOptions", "force_limit", force_limit, "N");
  param::positive("GraspOptions", "hinge_half_width", hinge_half_width, "m");
}

const char* to_string(GraspEvent::Kind kind) noexcept {
  switch (kind) {
    case GraspEvent::Kind::kEngaged:
      return "engaged";
    case GraspEvent::Kind::kReleased:
      return "released";
    case GraspEvent::Kind::kSlipped:
      return "slipped";
    case GraspEvent::Kind::kMissed:
      return "missed";
  }
  return "unknown";
}

GraspManager::GraspManager(const motion::Motion& motion, MujocoRobot& robot,
                           const GraspOptions& options)
    : motion_(&motion), robot_(&robot), options_(options) {
  options_.validate();
  site_.fill(-1);
  const mjModel* m = robot.model();
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const auto& phases = motion.sequence.phases(l);
    for (std::size_t p = 0; p < phases.size(); ++p) {
      if (phases[p].kind != motion::PhaseKind::kContact ||
          phases[p].contact.kind != motion::ContactKind::kGrasp) {
        continue;
      }
      const std::string& site = options_.grasp_sites[static_cast<std::size_t>(l)];
      if (site.empty()) {
        throw std::invalid_argument("GraspManager: " + std::string(limb_name(l)) +
                                    " has a grasp phase but no GraspOptions.grasp_sites entry");
      }
      if (site_[static_cast<std::size_t>(l)] < 0) {
        site_[static_cast<std::size_t>(l)] = mj_name2id(m, mjOBJ_SITE, site.c_str());
        if (site_[static_cast<std::size_t>(l)] < 0) {
          throw std::invalid_argument("GraspManager: grasp site '" + site + "' not in the model");
        }
      }
      Phase ph;
      ph.limb = l;
      ph.phase = static_cast<int>(p);
      ph.weld = robot.find_weld(grasp_weld_name(l, ph.phase));
      if (ph.weld < 0) {
        throw std::invalid_argument("GraspManager: no grasp weld '" + grasp_weld_name(l, ph.phase) +
                                    "' for " + limb_name(l) +
                                    " (scene not made by make_scene with grasp_bodies?)");
      }
      ph.start = phases[p].start;
      ph.end = phases[p].end;
      ph.contact = &phases[p].contact;
      for (const GraspOptions::Bar& b : options_.bar_geoms) {
        if (b.limb != l || b.phase != ph.phase) continue;
        ph.bar = mj_name2id(m, mjOBJ_GEOM, b.geom.c_str());
        if (ph.bar < 0) {
          throw std::invalid_argument("GraspManager: bar geom '" + b.geom + "' not in the model");
        }
      }
      phases_.push_back(ph);
    }
  }
  events_.reserve(4 * phases_.size() + 16);
}

void GraspManager::record(GraspEvent::Kind kind, double t, const Phase& p, double force,
                          double distance) noexcept {
  if (events_.size() >= events_.capacity()) return;  // never allocate in the loop
  GraspEvent e;
  e.kind = kind;
  e.time = t;
  e.limb = p.limb;
  e.phase = p.phase;
  e.force = force;
  e.distance = distance;
  events_.push_back(e);
}

void GraspManager::update(double t) noexcept {
  const mjData* d = robot_->data();
  // The first phase of a sequence is held from -inf, the last one to +inf (ContactSequence).
  const double t_first = motion_->sequence.start_time();
  const double t_last = motion_->sequence.end_time();
  for (Phase& p : phases_) {
    const bool first = p.start <= t_first + 1e-9;
    const bool last = p.end >= t_last - 1e-9;
    const bool in_phase = (first || t >= p.start - 1e-9) && (last || t < p.end - 1e-9);
    // A limb holds one bar at a time: the ground truth already has its weld wrench (computed
    // once per cycle in MujocoRobot), so it is not evaluated again here.
    const double force = p.engaged ? robot_->ground_truth()
                                         .limb_grasp_wrench[static_cast<std::size_t>(p.limb)]
                                         .head<3>()
                                         .norm()
                                   : 0.0;
    const int site = site_[static_cast<std::size_t>(p.limb)];
    const motion::Pose target = p.contact->pose_at(t);
    const double distance = (vec3(d->site_xpos + 3 * site) - target.position).norm();
    double& peak = peak_[static_cast<std::size_t>(p.limb)];
    // A released bar collides again once the hand's geoms are clear of it.
    if (p.bar_off && !p.engaged && robot_->limb_clearance(p.limb, p.bar) > 0.0) {
      robot_->set_environment_geom_collides(p.bar, true);
      p.bar_off = false;
    }
    if (p.engaged) {
      peak = std::max(peak, force);
      if (!in_phase) {
        robot_->release_weld(p.weld);
        p.engaged = false;
        p.done = true;
        record(GraspEvent::Kind::kReleased, t, p, force, distance);
      } else if (force > options_.force_limit) {
        robot_->release_weld(p.weld);
        p.engaged = false;
        p.done = true;
        record(GraspEvent::Kind::kSlipped, t, p, force, distance);
      }
      continue;
    }
    if (p.done) continue;
    if (!in_phase) {
      if (t >= p.end - 1e-9 && !last) {
        p.done = true;
        record(GraspEvent::Kind::kMissed, t, p, 0.0, distance);
      }
      continue;
    }
    const Matrix3d r_site = mat3(d->site_xmat + 9 * site);
    // A grasp with a free rotation (ContactSpec::free_rotation) is aligned when its bar axes are.
    const double angle =
        p.contact->free_rotation && options_.free_rotation[static_cast<std::size_t>(p.limb)]
            ? std::acos(std::clamp(r_site.col(1).dot(target.rotation.col(1)), -1.0, 1.0))
            : so3::log(r_site.transpose() * target.rotation).norm();
    if (distance <= options_.capture_distance && angle <= options_.capture_angle) {
      // A hinge turns about the grasp frame's y axis (along the bar) through its origin.
      const Vector3d axis(r_site(0, 1), r_site(1, 1), r_site(2, 1));
      // The grip is the hand's contact with its bar: the bar collides with nothing while held
      // (set before engaging, whose forward pass then has no contact with it).
      const bool bar_off = robot_->set_environment_geom_collides(p.bar, false);
      if (!robot_->engage_weld(p.weld, vec3(d->site_xpos + 3 * site), axis,
                               options_.hinge_half_width)) {
        if (bar_off) robot_->set_environment_geom_collides(p.bar, true);
        continue;
      }
      p.bar_off = bar_off;
      p.engaged = true;
      record(GraspEvent::Kind::kEngaged, t, p, 0.0, distance);
    }
  }
}

void GraspManager::reset() noexcept {
  for (Phase& p : phases_) {
    robot_->release_weld(p.weld);
    if (p.bar_off) robot_->set_environment_geom_collides(p.bar, true);
    p.engaged = p.done = p.bar_off = false;
  }
  events_.clear();
  peak_.fill(0.0);
}

int GraspManager::count(GraspEvent::Kind kind) const noexcept {
  int n = 0;
  for (const GraspEvent& e : events_)
    n += e.kind == kind ? 1 : 0;
  return n;
}

bool GraspManager::holding(int limb) const noexcept {
  for (const Phase& p : phases_) {
    if (p.limb == limb && p.engaged) return true;
  }
  return false;
}

}  // namespace mcpc::sim
