// The browser replay's recording (ReplayRecorder, through run_humanoid with replay_rate > 0)
// against the run's own log of the same cycles: every frame is a logged cycle, its pose gives the
// recorded CoM through mcpc's kinematics, its forces are the logged wrenches turned into the
// world. The viewer's tests (viewer_unit, viewer_browser) start from this log.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/transformed_motion.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"
#include "mcpc/mujoco/replay.hpp"
#include "mcpc/robot/kinematics.hpp"

namespace mcpc {
namespace {

TEST(Replay, EveryFrameIsALoggedCycleAndItsPoseGivesItsCom) {
  const motion::Motion m =
      motion::load_motion_file(std::string(MCPC_SOURCE_DIR) + "/examples/motions/walk_flat.yaml");
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  opt.duration = 2.0;  // the first step: a foot in the air and back
  opt.replay_rate = 50.0;
  const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
  ASSERT_FALSE(r.fell) << r.fall_reason;
  ASSERT_TRUE(r.replay);
  ASSERT_EQ(r.log_every, 1);
  const sim::ReplayLog& log = *r.replay;
  const double dt = opt.controller.controller.planner.control_dt;
  const int every = static_cast<int>(std::lround(1.0 / (opt.replay_rate * dt)));
  const std::size_t frames = log.t.size();
  // One frame every `every` cycles from the first: ceil(cycles / every).
  EXPECT_EQ(frames, (r.log.size() + static_cast<std::size_t>(every) - 1) / every);
  ASSERT_GT(frames, 90u);
  const int nj = log.model->num_joints();
  ASSERT_EQ(log.joints.size(), frames * static_cast<std::size_t>(nj));
  ASSERT_EQ(log.base_quaternion.size(), 4 * frames);
  ASSERT_EQ(log.limb_position.size(), 3 * kNumStandardLimbs * frames);
  robot::Kinematics kin(*log.model);
  robot::Configuration q(nj);
  bool lifted = false;
  for (std::size_t f = 0; f < frames; ++f) {
    const sim::HumanoidSample& s = r.log[f * static_cast<std::size_t>(every)];
    EXPECT_EQ(log.t[f], s.t) << f;
    if (f > 0) {
      EXPECT_NEAR(log.t[f] - log.t[f - 1], 1.0 / opt.replay_rate, 1e-9) << f;
    }
    EXPECT_EQ(log.contact_mask[f], s.contact_mask) << f;
    lifted = lifted || s.contact_mask != 3u;
    const double* qu = &log.base_quaternion[4 * f];
    EXPECT_NEAR(qu[0] * qu[0] + qu[1] * qu[1] + qu[2] * qu[2] + qu[3] * qu[3], 1.0, 1e-12) << f;
    q.base_position = Eigen::Map<const Vector3d>(&log.base_position[3 * f]);
    q.base_rotation = Eigen::Quaterniond(qu[0], qu[1], qu[2], qu[3]).toRotationMatrix();
    q.joints = Eigen::Map<const Eigen::VectorXd>(&log.joints[f * static_cast<std::size_t>(nj)], nj);
    kin.update(q);
    // The recorded pose is the ground truth the CoM was computed from (mcpc's kinematics of
    // MuJoCo's state): the same CoM to rounding.
    EXPECT_LT((kin.com() - s.com_true).norm(), 1e-9) << f;
    EXPECT_EQ(Vector3d(Eigen::Map<const Vector3d>(&log.com_true[3 * f])), s.com_true) << f;
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const std::size_t k = 3 * (f * kNumStandardLimbs + static_cast<std::size_t>(l));
      const robot::Pose end = kin.frame_pose(log.limb_frames[static_cast<std::size_t>(l)]);
      EXPECT_LT((Eigen::Map<const Vector3d>(&log.limb_position[k]) - end.position).norm(), 1e-12);
      EXPECT_LT((Eigen::Map<const Vector3d>(&log.limb_position[k]) -
                 s.limb_true[static_cast<std::size_t>(l)])
                    .norm(),
                1e-9)
          << f << " " << l;
      // Forces: the logged limb-frame wrench in the world, its normal the limb frame's z.
      const Vector3d measured =
          end.rotation * s.limb_measured[static_cast<std::size_t>(l)].head<3>();
      EXPECT_LT((Eigen::Map<const Vector3d>(&log.force_measured[k]) - measured).norm(),
                1e-9 * (1.0 + measured.norm()));
      EXPECT_EQ(log.normal_measured[f * kNumStandardLimbs + static_cast<std::size_t>(l)],
                s.limb_measured[static_cast<std::size_t>(l)](2));
    }
  }
  EXPECT_TRUE(lifted);  // a frame in single support: the mask is not constant
}

}  // namespace
}  // namespace mcpc
