// A motion of two feet side by side for 3 s (the standing tests of the full-body layer).
#pragma once

namespace mcpc::test {

inline constexpr const char* kStandMotion = R"(
name: stand
description: "standing in double support"
defaults: {mu: 0.6, margin: 0.01, size: [0.24, 0.14]}
reference: {rule: support_centre, vertical_offset: 0.95}
contacts:
  lf0: {position: [0, 0.1, 0]}
  rf0: {position: [0, -0.1, 0]}
limbs:
  left_foot:
    - {start: 0, end: 3, contact: lf0}
  right_foot:
    - {start: 0, end: 3, contact: rf0}
)";

}  // namespace mcpc::test
