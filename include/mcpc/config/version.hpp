// The library version. CMakeLists.txt reads it from here (project(VERSION)), so this header is
// the one place it is written.
#pragma once

#define MCPC_VERSION_MAJOR 0
#define MCPC_VERSION_MINOR 1
#define MCPC_VERSION_PATCH 0
#define MCPC_VERSION_STRING "0.1.0"

namespace mcpc {
/// Library version string ("major.minor.patch").
inline const char* version() noexcept { return MCPC_VERSION_STRING; }
}  // namespace mcpc
