// Example: the integration loop of the README, runnable. A real robot's driver implements
// mcpc::RobotInterface; here the centroidal plant stands in for it (sim/centroidal_plant_robot),
// so the loop reads sensors through the HAL, validates them, runs one Controller::update() and
// sends the result, at 500 Hz for 3 s, standing on two feet while the CoM reference sways.
#include <cstdio>
#include <mcpc/mcpc.hpp>
#include <mcpc/sim/centroidal_plant_robot.hpp>

namespace {
// The motion layer: CoM reference 3 cm left / right of the centre, switching every second.
class Sway final : public mcpc::CentroidalReferenceSource {
 public:
  mcpc::CentroidalReference reference(double t) const noexcept override {
    mcpc::CentroidalReference r;
    r.com = {0.02, (static_cast<int>(t) % 2 == 0 ? 0.03 : -0.03), 0.95};
    return r;
  }
};

mcpc::contact::Contact sole(int limb, double y) {
  mcpc::contact::SurfaceContactParams p;
  p.limb = limb;
  p.vertices = {{-0.10, -0.065, 0}, {0.14, -0.065, 0}, {0.14, 0.065, 0}, {-0.10, 0.065, 0}};
  auto c = mcpc::contact::Contact::surface(p);  // mu = 0.6, 4 ridges (the paper's)
  c.set_pose(mcpc::Matrix3d::Identity(), {0.0, y, 0.0});
  return c;
}
}  // namespace

int main() {
  // --- begin README excerpt ---
  mcpc::ControllerParams params;        // Tables I-III; params.planner.mass = your robot [kg]
  mcpc::Controller controller(params);  // allocates everything; throws on a bad parameter
  mcpc::CentroidalPlantRobot robot(mcpc::CentroidalPlantParams{});  // your RobotInterface
  mcpc::SensorValidator validator(robot.layout());
  mcpc::SensorReadings sensors(robot.layout());
  mcpc::contact::ContactSet contacts(8);  // C^d, kept up to date by your motion layer
  contacts.add(sole(mcpc::to_index(mcpc::Limb::kLeftFoot), 0.1));
  contacts.add(sole(mcpc::to_index(mcpc::Limb::kRightFoot), -0.1));
  Sway motion;
  const mcpc::Vector3d zero = mcpc::Vector3d::Zero();
  const auto start = mcpc::CentroidalState::from_euler({0.02, 0, 0.95}, zero, zero, zero);
  robot.plant().reset(start);
  if (!controller.reset(start)) {  // refuses a non-finite or inconsistent state, and says why
    std::fprintf(stderr, "%s\n", controller.output().message);
    return 1;
  }
  controller.warm_start(contacts);  // outside the loop: the first update() starts warm
  mcpc::ControllerInput in;
  in.contacts = &contacts;
  std::array<mcpc::LimbWrenchCommand, mcpc::kMaxLimbs> wrenches{};
  for (int k = 0; k < 1500; ++k) {  // your real-time loop, every params.planner.control_dt
    robot.read(sensors);
    const mcpc::SensorCheckResult check = validator.check(sensors);
    if (!check.ok()) break;  // hold your last command; check.message() says which reading
    in.actual = robot.estimated_state();  // r^a from your state estimator
    for (int l = 0; l < 2; ++l) {         // p^d, R^d: here the (static) contact poses
      const auto* c = contacts.find(l);
      if (c == nullptr) continue;  // a swinging limb: take p^d, R^d from its swing trajectory
      in.limbs[l] = {c->position(), c->rotation(),
                     mcpc::ft_to_limb_frame(sensors.ft[l], robot.layout().ft_placement[l])};
    }
    const mcpc::ControllerOutput& out = controller.update(in, motion);  // noexcept, no malloc
    // A position-controlled robot sends out.desired (CoM, base) and out.limbs[l].compliance_*
    // to its whole-body IK (mcpc::robot::WholeBodyIk); the plant takes the limb wrenches.
    for (int l = 0; l < 2; ++l) {  // moments of w_l^d are about p^d
      wrenches[l] = {out.limbs[l].in_contact, in.limbs[l].desired_position,
                     in.limbs[l].desired_rotation, out.limbs[l].desired_wrench_world};
    }
    robot.write_limb_wrenches(wrenches);
    robot.plant().step(params.planner.control_dt);
  }
  // --- end README excerpt ---
  const auto& out = controller.output();
  const auto& t = out.times;
  std::printf("integration_loop: status %s, CoM (%.4f, %.4f, %.4f) m after %.1f s\n",
              mcpc::to_string(out.status), robot.estimated_state().com.x(),
              robot.estimated_state().com.y(), robot.estimated_state().com.z(), out.time);
  std::printf(
      "last update [us]: total %.1f = reference %.1f + preview %.1f + projection %.1f + "
      "feedback %.1f + distribution %.1f + damping %.1f\n",
      t.total, t.reference, t.preview, t.projection, t.feedback, t.distribution, t.damping);
  return out.status == mcpc::ControllerStatus::kOk ? 0 : 1;
}
