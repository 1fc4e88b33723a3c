// Number formatting for the contact modules' error messages (contact and wrench distribution:
// both impl headers end up in one translation unit of a header-only build).
#pragma once

#include <cstdio>
#include <string>

namespace mcpc::contact::detail {

/// v with all 17 significant digits (the exact double a parameter held).
inline std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

}  // namespace mcpc::contact::detail
