// libFuzzer target: the YAML motion loader (src/io/motion_file.cpp) on arbitrary text.
// Contract (motion_file.hpp): a damaged file fails with MotionFileError naming line and key;
// anything else escaping (another exception type, a crash, a hang, a leak, undefined behaviour)
// is a finding. A loaded motion must give a timeline without throwing.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "mcpc/motion/motion_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  try {
    const mcpc::motion::Motion motion = mcpc::motion::load_motion_string(yaml, "<fuzz>");
    (void)motion.make_timeline();
  } catch (const mcpc::motion::MotionFileError&) {
    // The documented failure.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "motion file: undocumented exception: %s\n", e.what());
    std::abort();
  }
  return 0;
}
