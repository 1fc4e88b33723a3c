#include "start_posture.hpp"

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/math/so3.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/whole_body_ik.hpp"

namespace mcpc::sim::detail {

namespace {
std::string point(const Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
  return buf;
}
}  // namespace

robot::Configuration solve_start_posture(const StartPostureProblem& p) {
  const robot::RobotModel& model = *p.model;
  const WholeBodyInput& in0 = *p.input;
  const std::array<WholeBodyLimbFrames, kNumStandardLimbs>& limbs = *p.limbs;
  const Eigen::VectorXd& posture = p.posture;
  const Matrix3d& base0 = p.base_rotation;
  const std::array<robot::Pose, kNumStandardLimbs>& crouch_end = p.crouch_end;
  const std::array<robot::Pose, kNumStandardLimbs>& crouch_grasp = p.crouch_grasp;
  robot::Configuration q0 = p.crouch;
  robot::WholeBodyIkParams ikp;
  ikp.max_iterations = 300;
  ikp.posture_gain = 0.0;
  ikp.max_tasks = 2 + kNumStandardLimbs;
  robot::WholeBodyIk ik(model, ikp);
  ik.set_target_position(ik.add_com_task(Vector3d::Constant(10.0)), p.com);
  ik.set_target_rotation(ik.add_base_orientation_task(Vector3d::Constant(10.0)), base0);
  std::array<int, kNumStandardLimbs> task{}, task_frame{};
  std::array<Vector6d, kNumStandardLimbs> task_weight{};
  std::array<robot::Pose, kNumStandardLimbs> from{};
  task.fill(-1);
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    if (!in0.limbs[li].active) continue;
    const WholeBodyLimbFrames& frames = limbs[li];
    const bool grasp = in0.limbs[li].grasp && !frames.grasp.empty();
    const int f = model.frame_index(grasp ? frames.grasp : frames.end);
    Vector6d weight = Vector6d::Constant(100.0);
    if (in0.limbs[li].free_rotation && frames.free_rotation) {
      weight(grasp ? 4 : 5) = 0.0;  // as WholeBodyController
    }
    task[li] = ik.add_frame_task(f, weight);
    task_frame[li] = f;
    task_weight[li] = weight;
    const robot::Pose& c = grasp ? crouch_grasp[li] : crouch_end[li];
    from[li].rotation = base0 * c.rotation;
    from[li].position = q0.base_position + base0 * c.position;
  }
  ik.set_posture(posture);
  constexpr int kStages = 10;
  auto homotopy = [&](robot::Configuration& q,
                      const std::array<robot::Pose, kNumStandardLimbs>& a) {
    robot::IkResult r;
    for (int k = 1; k <= kStages; ++k) {
      const double s = static_cast<double>(k) / kStages;
      for (int l = 0; l < kNumStandardLimbs; ++l) {
        const std::size_t li = static_cast<std::size_t>(l);
        if (task[li] < 0) continue;
        robot::Pose target;
        target.position = (1.0 - s) * a[li].position + s * in0.limbs[li].position;
        target.rotation =
            a[li].rotation *
            so3::exp(s * so3::log(a[li].rotation.transpose() * in0.limbs[li].rotation));
        ik.set_target(task[li], target);
      }
      r = ik.solve(q);
    }
    return r;
  };
  // A start is accepted within 0.1 mm and 0.1 mrad of every target, not only at the solver's
  // 1e-7: an ill-conditioned arm (Atlas's 6-DoF arm with its grasp frame 8 cm further out) can
  // stall at 2e-5 rad, far below anything the contacts notice (0.1 mrad tilts a 0.13 m half-sole
  // by 13 um; a grip captures within centimetres) and the loop's IK closes it in the first cycles.
  constexpr double kStartPositionTolerance = 1e-4, kStartOrientationTolerance = 1e-4;
  auto reached = [&](const robot::IkResult& r) {
    return r.status == robot::IkStatus::kConverged ||
           (r.max_position_error <= kStartPositionTolerance &&
            r.max_orientation_error <= kStartOrientationTolerance);
  };
  const robot::Configuration q_start = q0;
  robot::IkResult ir = homotopy(q0, from);
  // A hand the homotopy leaves in a local minimum (joint limits on the way: Atlas's arms have
  // one-sided elbow and forearm ranges) starts again from random joint positions of its own
  // chain (the joints no other limb shares), the same seeds every run: the hands are put on their
  // targets first with the base held, and the whole body follows from there.
  constexpr int kRetries = 128;
  if (!reached(ir)) {
    std::vector<int> own[kNumStandardLimbs];
    std::vector<int> uses(static_cast<std::size_t>(model.num_joints()), 0);
    auto chain = [&](int frame) {
      std::vector<int> joints;
      for (int b = model.frame(frame).body; b > 0; b = model.body(b).parent)
        joints.push_back(b - 1);  // joint i moves body i + 1
      return joints;
    };
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const WholeBodyLimbFrames& frames = limbs[static_cast<std::size_t>(l)];
      if (frames.end.empty()) continue;
      for (int j : chain(model.frame_index(frames.end)))
        ++uses[static_cast<std::size_t>(j)];
    }
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      if (task[li] < 0 || !is_hand(l)) continue;
      for (int j : chain(model.frame_index(limbs[li].end))) {
        if (uses[static_cast<std::size_t>(j)] == 1) own[li].push_back(j);
      }
    }
    robot::Kinematics kin(model);
    // The hands alone first (the base free to move but upright), so that the whole-body solve
    // starts with them on their targets and moves the feet and the CoM to theirs.
    robot::WholeBodyIkParams hp = ikp;
    hp.max_tasks = 1 + kNumStandardLimbs;
    robot::WholeBodyIk hands(model, hp);
    hands.set_target_rotation(hands.add_base_orientation_task(Vector3d::Constant(10.0)), base0);
    std::array<int, kNumStandardLimbs> hand_task{};
    hand_task.fill(-1);
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      if (own[li].empty()) continue;
      hand_task[li] = hands.add_frame_task(task_frame[li], task_weight[li]);
      robot::Pose target;
      target.position = in0.limbs[li].position;
      target.rotation = in0.limbs[li].rotation;
      hands.set_target(hand_task[li], target);
    }
    hands.set_posture(posture);
    robot::IkResult best = ir;
    robot::Configuration best_q = q0;
    for (int seed = 1; seed <= kRetries && !reached(ir); ++seed) {
      std::mt19937 rng(static_cast<unsigned>(seed));
      robot::Configuration q = q_start;
      for (const std::vector<int>& joints : own) {
        for (int j : joints) {
          const robot::Joint& jt = model.joint(j);
          const double lo = std::isfinite(jt.lower) ? jt.lower : -M_PI;
          const double hi = std::isfinite(jt.upper) ? jt.upper : M_PI;
          q.joints(j) = std::uniform_real_distribution<double>(lo, hi)(rng);
        }
      }
      if (hands.solve(q).status != robot::IkStatus::kConverged) continue;
      kin.update(q);
      std::array<robot::Pose, kNumStandardLimbs> a = from;
      for (int l = 0; l < kNumStandardLimbs; ++l) {
        const std::size_t li = static_cast<std::size_t>(l);
        if (task[li] >= 0) a[li] = kin.frame_pose(task_frame[li]);
      }
      ir = homotopy(q, a);
      if (reached(ir)) q0 = q;
      if (ir.max_position_error < best.max_position_error) {
        best = ir;
        best_q = q;
      }
    }
    if (!reached(ir)) {
      ir = best;
      q0 = best_q;
    }
  }
  // A free rotation (a palm on a wall, a hand round a bar: ContactSpec::free_rotation) is
  // settled by the posture: the homotopy leaves it wherever its path ended (Atlas's 2-axis wrist
  // 0.05 rad from its limit on scaffold_wall), so the solution is moved within what the tasks
  // leave free toward the robot's posture, one posture step and a converged solve at a time.
  bool free = false;
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    free = free || (task[li] >= 0 && in0.limbs[li].free_rotation && limbs[li].free_rotation);
  }
  if (free && reached(ir)) {
    constexpr int kPostureSteps = 200;
    ik.set_posture_gain(0.1);
    for (int k = 0; k < kPostureSteps; ++k) {
      robot::Configuration q = q0;
      if (!reached(ik.solve(q))) break;
      q0 = q;
    }
    ik.set_posture_gain(0.0);
  }
  if (!reached(ir)) {
    std::string worst = "the CoM";
    if (ir.worst_task == 1) worst = "the base orientation";
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      if (ir.worst_task >= 0 && task[static_cast<std::size_t>(l)] == ir.worst_task) {
        worst = limb_name(l);
      }
    }
    // What stops it is usually a joint on its limit: name them.
    std::string limits;
    for (int j = 0; j < model.num_joints(); ++j) {
      const robot::Joint& jt = model.joint(j);
      const double q = q0.joints(j);
      if (q <= jt.lower + 1e-6 || q >= jt.upper - 1e-6) {
        limits += (limits.empty() ? "" : ", ") + jt.name +
                  (q <= jt.lower + 1e-6 ? " (lower)" : " (upper)");
      }
    }
    throw std::invalid_argument(
        "motion '" + p.motion_name +
        "': no initial posture reaches the first contacts and CoM reference (IK error " +
        std::to_string(ir.max_position_error) + " m, " + std::to_string(ir.max_orientation_error) +
        " rad, worst: " + worst + "; joints on a limit: " + (limits.empty() ? "none" : limits) +
        "; the fitted targets: the CoM at " + point(p.com) +
        [&] {
          std::string t;
          for (int l = 0; l < kNumStandardLimbs; ++l) {
            if (task[static_cast<std::size_t>(l)] >= 0) {
              t += std::string(", the ") + limb_name(l) + " at " +
                   point(in0.limbs[static_cast<std::size_t>(l)].position);
            }
          }
          return t;
        }() +
        " m)");
  }
  return q0;
}

}  // namespace mcpc::sim::detail
