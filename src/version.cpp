#include "mcpc/version.hpp"

namespace mcpc {
const char* version() noexcept { return "0.1.0"; }
}  // namespace mcpc
