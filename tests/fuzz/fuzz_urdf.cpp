// libFuzzer target: the URDF loader (src/io/urdf_loader.cpp) on arbitrary XML text.
// Contract (robot_model.hpp): malformed or implausible models throw std::invalid_argument naming
// what is wrong; anything else escaping, a crash, a hang, a leak or undefined behaviour is a
// finding. A loaded model must have finite masses and inertias.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

#include "mcpc/robot/robot_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    const mcpc::robot::RobotModel model = mcpc::robot::RobotModel::from_urdf_string(xml);
    for (int i = 0; i < model.num_bodies(); ++i) {
      const auto& body = model.body(i);
      if (!std::isfinite(body.mass) || !body.com.allFinite() || !body.inertia.allFinite()) {
        std::fprintf(stderr, "urdf: body %d loaded with a non-finite mass or inertia\n", i);
        std::abort();
      }
    }
  } catch (const std::invalid_argument&) {
    // The documented failure.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "urdf: undocumented exception: %s\n", e.what());
    std::abort();
  }
  return 0;
}
