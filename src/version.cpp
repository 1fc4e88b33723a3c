#include "mcpc/version.hpp"

namespace mcpc {
const char* version() noexcept { return MCPC_VERSION_STRING; }  // project(VERSION) in CMake
}  // namespace mcpc
