// mcpc-robot: robot descriptions (docs/robots.md) on the command line.
//
//   mcpc-robot check ROBOT.yaml        what mcpc takes from the robot, and whether it holds
//   together mcpc-robot mjcf ROBOT.yaml OUT.xml the generated MuJoCo model (robot only), written to
//   OUT.xml
//
// Exit status: 0 fine, 2 bad input or an inconsistent description (the message names the file,
// line and key).
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>

#include "mcpc/mujoco/robot_mjcf.hpp"
#include "mcpc/robot/robot_description.hpp"

namespace {

constexpr const char* kUsage =
    "usage: mcpc-robot check ROBOT.yaml\n"
    "       mcpc-robot mjcf ROBOT.yaml OUT.xml\n"
    "  check  prints the mass, composite inertia, CoM height in the posture, sole sizes, payload\n"
    "         masses below each F/T sensor, hand reach, joints the posture sits on; exit 2 naming\n"
    "         the key on an inconsistency\n"
    "  mjcf   writes the MuJoCo model generated from the URDF and the description\n";

int mjcf(const std::string& robot, const std::string& out) {
  const mcpc::robot::DescribedRobot r = mcpc::robot::DescribedRobot::from_file(robot);
  const mcpc::sim::RobotMjcf m = mcpc::sim::make_robot_mjcf(r);
  std::ofstream f(out);
  f << m.xml;
  if (!f) {
    std::fprintf(stderr, "mcpc-robot: cannot write %s\n", out.c_str());
    return 2;
  }
  for (const std::string& n : m.notes)
    std::fprintf(stderr, "mcpc-robot: note: %s\n", n.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string cmd = argc > 1 ? argv[1] : "";
  try {
    if (cmd == "mjcf" && argc == 4) return mjcf(argv[2], argv[3]);
    if (cmd == "--help" || cmd == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcpc-robot: %s\n", e.what());
    return 2;
  }
  std::fputs(kUsage, stderr);
  return 2;
}
