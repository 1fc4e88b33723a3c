#pragma once

namespace mcpc {
/// Library version string ("major.minor.patch").
const char* version() noexcept;
}  // namespace mcpc
