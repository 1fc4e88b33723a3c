#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "common/alloc_counter.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/motion/contact_sequence.hpp"

namespace {

using mcpc::Limb;
using mcpc::Vector3d;
using namespace mcpc::motion;

constexpr int kLF = mcpc::to_index(Limb::kLeftFoot);
constexpr int kRF = mcpc::to_index(Limb::kRightFoot);
constexpr int kLH = mcpc::to_index(Limb::kLeftHand);

ContactSpec foot_at(double x, double y, double z = 0.0) {
  Pose p;
  p.position = Vector3d(x, y, z);
  return make_rectangle_contact(p, 0.24, 0.14, 0.6, 0.01);
}

// One step of the right foot: DS [0, 1), RF swing [1, 1.8), DS [1.8, 3].
ContactSequence one_step() {
  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 3.0, foot_at(0, 0.1));
  s.add_contact_phase(Limb::kRightFoot, 0.0, 1.0, foot_at(0, -0.1));
  s.add_swing_phase(Limb::kRightFoot, 1.0, 1.8);
  s.add_contact_phase(Limb::kRightFoot, 1.8, 3.0, foot_at(0.3, -0.1));
  s.finalize();
  return s;
}

// Expects finalize() to throw a SequenceError for `limb` whose message contains `needle`.
void expect_rejected(ContactSequence& s, int limb, double time, const std::string& needle) {
  try {
    s.finalize();
    FAIL() << "accepted an invalid sequence (expected: " << needle << ")";
  } catch (const SequenceError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.limb(), limb) << what;
    EXPECT_DOUBLE_EQ(e.time(), time) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    if (limb >= 0) {
      EXPECT_NE(what.find(mcpc::limb_name(limb)), std::string::npos) << what;
    }
  }
  EXPECT_FALSE(s.finalized());
}

TEST(ContactSequence, RejectsTimeGoingBackwards) {
  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 2.0, foot_at(0, 0.1));
  s.add_contact_phase(Limb::kRightFoot, 1.0, 0.5, foot_at(0, -0.1));
  expect_rejected(s, kRF, 1.0, "time goes backwards");
}

TEST(ContactSequence, RejectsOverlappingPhasesOfOneLimb) {
  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 2.0, foot_at(0, 0.1));
  s.add_contact_phase(Limb::kLeftFoot, 1.5, 3.0, foot_at(0.3, 0.1));
  expect_rejected(s, kLF, 1.5, "overlaps");
}

TEST(ContactSequence, RejectsSwingWithoutTarget) {
  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 3.0, foot_at(0, 0.1));
  s.add_contact_phase(Limb::kRightFoot, 0.0, 1.0, foot_at(0, -0.1));
  s.add_swing_phase(Limb::kRightFoot, 1.0, 1.8);
  expect_rejected(s, kRF, 1.8, "without a target");
}

TEST(ContactSequence, RejectsSwingWhoseTargetDoesNotStartAtItsEnd) {
  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 3.0, foot_at(0, 0.1));
  s.add_contact_phase(Limb::kRightFoot, 0.0, 1.0, foot_at(0, -0.1));
  s.add_swing_phase(Limb::kRightFoot, 1.0, 1.8);
  s.add_contact_phase(Limb::kRightFoot, 2.0, 3.0, foot_at(0.3, -0.1));
  expect_rejected(s, kRF, 1.8, "without a target");
}

TEST(ContactSequence, RejectsSwingWithoutSource) {
  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 3.0, foot_at(0, 0.1));
  s.add_swing_phase(Limb::kLeftHand, 0.5, 1.0);
  s.add_contact_phase(Limb::kLeftHand, 1.0, 3.0, foot_at(0.3, 0.3, 1.0));
  expect_rejected(s, kLH, 0.5, "without a source");
}

TEST(ContactSequence, RejectsIntervalWithoutSupport) {
  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 1.0, foot_at(0, 0.1));
  s.add_contact_phase(Limb::kRightFoot, 1.2, 3.0, foot_at(0, -0.1));
  expect_rejected(s, -1, 1.0, "no limb is in contact");
}

TEST(ContactSequence, RejectsInvalidContactAndEmptySequence) {
  ContactSequence s;
  ContactSpec bad = foot_at(0, 0.1);
  bad.friction = -0.6;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 1.0, bad);
  expect_rejected(s, kLF, 0.0, "friction");
  ContactSequence empty;
  expect_rejected(empty, -1, 0.0, "empty");
  EXPECT_THROW(s.add_contact_phase(mcpc::kMaxLimbs, 0.0, 1.0, foot_at(0, 0)),
               std::invalid_argument);
}

TEST(ContactSequence, PhaseQueriesAtBoundaries) {
  const ContactSequence s = one_step();
  EXPECT_DOUBLE_EQ(s.start_time(), 0.0);
  EXPECT_DOUBLE_EQ(s.end_time(), 3.0);
  // [start, end): at t = 1.0 the right foot swings already, at 1.8 it is in contact again.
  EXPECT_EQ(s.phase(kRF, std::nextafter(1.0, 0.0)).kind, PhaseKind::kContact);
  EXPECT_EQ(s.phase(kRF, 1.0).kind, PhaseKind::kSwing);
  EXPECT_EQ(s.phase(kRF, std::nextafter(1.8, 0.0)).kind, PhaseKind::kSwing);
  EXPECT_EQ(s.phase(kRF, 1.8).kind, PhaseKind::kContact);
  const PhaseInfo sw = s.phase(kRF, 1.4);
  EXPECT_EQ(sw.index, 1);
  EXPECT_DOUBLE_EQ(sw.start, 1.0);
  EXPECT_DOUBLE_EQ(sw.end, 1.8);
  EXPECT_NEAR(sw.progress, 0.5, 1e-12);
  ASSERT_NE(sw.contact, nullptr);
  ASSERT_NE(sw.previous, nullptr);
  EXPECT_DOUBLE_EQ(sw.contact->pose.position.x(), 0.3);
  EXPECT_DOUBLE_EQ(sw.previous->pose.position.x(), 0.0);
  // Held before and after the motion, with infinite phase bounds there.
  EXPECT_EQ(s.phase(kLF, -5.0).kind, PhaseKind::kContact);
  EXPECT_EQ(s.phase(kRF, 10.0).kind, PhaseKind::kContact);
  EXPECT_TRUE(std::isinf(s.phase(kRF, 10.0).end));
  EXPECT_TRUE(std::isinf(s.phase(kRF, -1.0).start));
  EXPECT_EQ(s.phase(kLH, 1.0).kind, PhaseKind::kFree);
  EXPECT_EQ(s.phase(99, 1.0).kind, PhaseKind::kFree);
}

TEST(ContactSequence, ContactSetNextContactAndSwitchTimes) {
  const ContactSequence s = one_step();
  const ContactSet ds = s.contacts_at(0.5);
  EXPECT_EQ(ds.count, 2);
  EXPECT_TRUE(ds.has(kLF) && ds.has(kRF));
  const ContactSet ss = s.contacts_at(1.0);
  ASSERT_EQ(ss.count, 1);
  EXPECT_EQ(ss.contacts[0].limb, kLF);
  EXPECT_FALSE(ss.has(kRF));
  EXPECT_EQ(s.contacts_at(1.8).count, 2);

  const ContactSpec* next = s.next_contact(kRF, 0.5);
  ASSERT_NE(next, nullptr);
  EXPECT_DOUBLE_EQ(next->pose.position.x(), 0.3);
  EXPECT_DOUBLE_EQ(s.next_contact_time(kRF, 0.5), 1.8);
  EXPECT_EQ(s.next_contact(kRF, 1.8), nullptr);  // strictly after
  EXPECT_EQ(s.next_contact(kLF, 0.0), nullptr);

  EXPECT_DOUBLE_EQ(s.next_switch_time(0.0), 1.0);
  EXPECT_DOUBLE_EQ(s.next_switch_time(1.0), 1.8);
  EXPECT_DOUBLE_EQ(s.next_switch_time(1.8), 3.0);
  EXPECT_TRUE(std::isinf(s.next_switch_time(3.0)));
  const std::vector<double> sw = s.switch_times();
  ASSERT_EQ(sw.size(), 4u);
  EXPECT_DOUBLE_EQ(sw[1], 1.0);
}

TEST(ContactSequence, LimbTargetFollowsContactsAndSwing) {
  const ContactSequence s = one_step();
  const LimbTarget before = s.limb_target(kRF, 0.9);
  EXPECT_EQ(before.kind, PhaseKind::kContact);
  EXPECT_TRUE(before.sample.pose.position.isApprox(Vector3d(0, -0.1, 0)));
  const LimbTarget mid = s.limb_target(kRF, 1.4);
  EXPECT_EQ(mid.kind, PhaseKind::kSwing);
  // Mid swing between coplanar contacts: the apex height (SwingParams default 0.1 m), half way.
  EXPECT_NEAR(mid.sample.pose.position.z(), 0.1, 1e-12);
  EXPECT_NEAR(mid.sample.pose.position.x(), 0.15, 1e-12);
  const SwingTrajectory* traj = s.swing_trajectory(kRF, 1);
  ASSERT_NE(traj, nullptr);
  EXPECT_EQ(s.swing_trajectory(kRF, 0), nullptr);
  EXPECT_EQ(s.limb_target(kLH, 1.0).kind, PhaseKind::kFree);
}

TEST(ContactSequence, MovingContactPoseAndVelocity) {
  ContactSpec c = foot_at(0, 0.1);
  c.motion.translation_amplitude = Vector3d(0.02, 0, 0);
  c.motion.rotation_amplitude = Vector3d(2.0 * M_PI / 180.0, 0, 0);
  c.motion.period = 2.0;
  c.validate();
  // Quarter period: the full amplitude.
  const Pose q = c.pose_at(0.5);
  EXPECT_NEAR(q.position.x(), 0.02, 1e-15);
  EXPECT_NEAR(mcpc::so3::log(q.rotation).x(), 2.0 * M_PI / 180.0, 1e-12);
  // Velocity against central differences of the pose (error O(h^2 w^3 A) ~ 1e-10).
  const double h = 1e-5, t = 0.3;
  const Vector3d fd = (c.pose_at(t + h).position - c.pose_at(t - h).position) / (2 * h);
  const Vector3d fw =
      mcpc::so3::log(c.pose_at(t + h).rotation * c.pose_at(t - h).rotation.transpose()) / (2 * h);
  const mcpc::Vector6d v = c.velocity_at(t);
  EXPECT_LT((v.head<3>() - fd).norm(), 1e-8);
  EXPECT_LT((v.tail<3>() - fw).norm(), 1e-8);

  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 4.0, c);
  s.finalize();
  EXPECT_NEAR(s.contacts_at(0.5).contacts[0].pose.position.x(), 0.02, 1e-15);
  EXPECT_NEAR(s.limb_target(kLF, 0.5).sample.pose.position.x(), 0.02, 1e-15);
}

TEST(ContactSequence, GraspContactFrames) {
  Pose p;
  p.position = Vector3d(0.3, 0.2, 1.2);
  const ContactSpec g = make_grasp_contact(p, 0.02, 0.08, 4);
  ASSERT_EQ(g.num_vertices, 8);
  for (int i = 0; i < g.num_vertices; ++i) {
    const Pose& v = g.vertex_frames[static_cast<size_t>(i)];
    // On the bar surface, normal radial (perpendicular to the bar axis y).
    EXPECT_NEAR(Vector3d(v.position.x(), 0, v.position.z()).norm(), 0.02, 1e-15);
    EXPECT_NEAR(std::abs(v.position.y()), 0.04, 1e-15);
    EXPECT_NEAR(v.rotation.col(2).y(), 0.0, 1e-15);
    EXPECT_TRUE(v.rotation.col(2).isApprox(v.position.cwiseProduct(Vector3d(1, 0, 1)) / 0.02));
  }
  EXPECT_LT(g.local_centre().norm(), 1e-15);  // symmetric: the normals cancel
  EXPECT_THROW(make_grasp_contact(p, 0.02, 0.08, 5), std::invalid_argument);
  EXPECT_THROW(make_rectangle_contact(p, 0.24, 0.14, 0.6, 0.08), std::invalid_argument);
}

TEST(ContactSequence, SurfacePolygonMustBeConvexCounterClockwise) {
  ContactSpec c = make_rectangle_contact(Pose{}, 0.24, 0.14);
  EXPECT_NO_THROW(c.validate());
  std::swap(c.vertex_frames[1], c.vertex_frames[3]);  // clockwise
  EXPECT_THROW(c.validate(), std::invalid_argument);
  // Pentagram: left turns only, but it winds twice.
  ContactSpec star = c;
  star.num_vertices = 5;
  for (int i = 0; i < 5; ++i) {
    const double a = 2.0 * M_PI * (2 * i) / 5.0;
    star.vertex_frames[static_cast<size_t>(i)].position = Vector3d(std::cos(a), std::sin(a), 0);
  }
  EXPECT_THROW(star.validate(), std::invalid_argument);
  ContactSpec concave = c;
  concave.num_vertices = 4;
  const double xy[4][2] = {{0, 0}, {1, 0}, {0.2, 0.2}, {0, 1}};
  for (size_t i = 0; i < 4; ++i) {
    concave.vertex_frames[i].position = Vector3d(xy[i][0], xy[i][1], 0);
  }
  EXPECT_THROW(concave.validate(), std::invalid_argument);
}

TEST(ContactSequence, QueriesAllocateNothing) {
  const ContactSequence s = one_step();
  double sink = 0.0;
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 2000; ++k) {
    const double t = -0.5 + 0.002 * k;
    const ContactSet set = s.contacts_at(t);
    sink += set.count + s.limb_target(kRF, t).sample.pose.position.z();
    sink += s.phase(kLF, t).progress + std::min(s.next_switch_time(t), 10.0);
    sink += s.next_contact(kRF, t) != nullptr ? 1.0 : 0.0;
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

// Moving contacts (Fig. 4E) are re-posed at every query: contacts_at() and limb_target() of a
// sequence with a moving floor under one foot and a swing of the other allocate nothing either.
TEST(ContactSequence, MovingContactQueriesAllocateNothing) {
  ContactSpec moving = foot_at(0, 0.1);
  moving.motion.translation_amplitude = Vector3d(0.02, 0.0, 0.01);
  moving.motion.rotation_amplitude = Vector3d(0.0, 2.0 * M_PI / 180.0, 0.0);
  moving.motion.period = 1.5;
  moving.validate();
  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 4.0, moving);
  s.add_contact_phase(Limb::kRightFoot, 0.0, 1.0, foot_at(0, -0.1));
  s.add_swing_phase(Limb::kRightFoot, 1.0, 1.8);
  s.add_contact_phase(Limb::kRightFoot, 1.8, 4.0, foot_at(0.3, -0.1));
  s.finalize();
  double sink = 0.0;
  int moved = 0;
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.002 * k;
    const ContactSet set = s.contacts_at(t);
    sink += set.contacts[0].pose.position.x() + s.limb_target(kRF, t).sample.pose.position.z();
    moved += std::abs(set.contacts[0].pose.position.x()) > 1e-3;
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_GT(moved, 1000);  // the floor did move under the queries
}

}  // namespace
