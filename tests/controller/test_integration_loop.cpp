// The README's centroidal integration loop (examples/integration_loop.cpp) as a whole, in one
// allocation scope: HAL read, validation, the state estimate, the contact set and the limb
// targets of a motion with a step (a swing and a touchdown), Controller::update(), HAL write and
// the plant step. Each part has its own allocation test; this one checks that nothing in how
// they are put together allocates (a copy of a contact, a std::function, a temporary vector).
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "common/alloc_counter.hpp"
#include "controller/bench_scenes.hpp"
#include "mcpc/hal/validator.hpp"
#include "mcpc/sim/centroidal_plant_robot.hpp"

namespace {

class Timeline final : public mcpc::CentroidalReferenceSource {
 public:
  explicit Timeline(const mcpc::motion::ReferenceTimeline& t) : t_(t) {}
  mcpc::CentroidalReference reference(double t) const noexcept override { return t_.sample(t); }

 private:
  const mcpc::motion::ReferenceTimeline& t_;
};

// Both feet (0-1 s), the right foot swings 0.2 m forward (1-1.8 s), both feet again (to 3 s).
mcpc::motion::Motion one_step() {
  mcpc::motion::ContactSequence seq;
  seq.add_contact_phase(mcpc::Limb::kLeftFoot, 0.0, 3.0, mcpc::test::sole(0.1));
  seq.add_contact_phase(mcpc::Limb::kRightFoot, 0.0, 1.0, mcpc::test::sole(-0.1));
  seq.add_swing_phase(mcpc::Limb::kRightFoot, 1.0, 1.8);
  mcpc::motion::ContactSpec ahead = mcpc::test::sole(-0.1);
  ahead.pose.position.x() += 0.2;
  seq.add_contact_phase(mcpc::Limb::kRightFoot, 1.8, 3.0, ahead);
  return mcpc::test::make_motion("one_step", seq);
}

}  // namespace

TEST(IntegrationLoop, WholeLoopAllocatesNothing) {
  const mcpc::motion::Motion motion = one_step();
  const mcpc::motion::ReferenceTimeline timeline = motion.make_timeline();
  const Timeline references(timeline);
  // Every contact of the motion converted once, before the loop (Contact::surface allocates).
  std::vector<const mcpc::motion::ContactSpec*> specs;
  std::vector<mcpc::contact::Contact> converted;
  for (int l = 0; l < 2; ++l) {
    for (const auto& ph : motion.sequence.phases(l)) {
      if (ph.kind != mcpc::motion::PhaseKind::kContact) continue;
      specs.push_back(&ph.contact);
      converted.push_back(mcpc::sim::to_contact(ph.contact, l));
    }
  }
  mcpc::ControllerParams params = mcpc::test::bench_params(false);
  mcpc::Controller controller(params);
  mcpc::CentroidalPlantRobot robot(mcpc::CentroidalPlantParams{});
  mcpc::SensorValidator validator(robot.layout());
  mcpc::SensorReadings sensors(robot.layout());
  mcpc::contact::ContactSet contacts(8);
  const mcpc::Vector3d zero = mcpc::Vector3d::Zero();
  const auto start = mcpc::CentroidalState::from_euler(timeline.sample(0.0).com, zero, zero, zero);
  robot.plant().reset(start);
  ASSERT_TRUE(controller.reset(start));
  mcpc::ControllerInput in;
  in.contacts = &contacts;
  std::array<mcpc::LimbWrenchCommand, mcpc::kMaxLimbs> wrenches{};
  const double dt = params.planner.control_dt;
  int ok = 0, cycles = 0, swinging = 0;
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 1500; ++k, ++cycles) {
    const double t = k * dt;
    robot.read(sensors);
    if (!validator.check(sensors).ok()) break;
    in.actual = robot.estimated_state();
    const mcpc::motion::ContactSet active = motion.sequence.contacts_at(t);
    contacts.clear();
    for (int i = 0; i < active.count; ++i) {
      const auto& a = active.contacts[static_cast<std::size_t>(i)];
      for (std::size_t k = 0; k < specs.size(); ++k) {
        if (specs[k] == a.spec) contacts.add(converted[k]);
      }
    }
    for (int l = 0; l < 2; ++l) {
      const auto target = motion.sequence.limb_target(l, t);
      swinging += target.kind == mcpc::motion::PhaseKind::kSwing;
      in.limbs[static_cast<std::size_t>(l)] = {
          target.sample.pose.position, target.sample.pose.rotation,
          mcpc::ft_to_limb_frame(sensors.ft[static_cast<std::size_t>(l)],
                                 robot.layout().ft_placement[static_cast<std::size_t>(l)])};
    }
    const mcpc::ControllerOutput& out = controller.update(in, references);
    ok += out.status == mcpc::ControllerStatus::kOk;
    for (int l = 0; l < 2; ++l) {
      const auto k = static_cast<std::size_t>(l);
      wrenches[k] = {out.limbs[k].in_contact, in.limbs[k].desired_position,
                     in.limbs[k].desired_rotation, out.limbs[k].desired_wrench_world};
    }
    robot.write_limb_wrenches(wrenches);
    robot.plant().step(dt);
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_EQ(cycles, 1500);  // no reading failed validation
  EXPECT_EQ(ok, cycles);
  EXPECT_EQ(swinging, 400);  // the swing was part of it: 0.8 s of the right foot
}
