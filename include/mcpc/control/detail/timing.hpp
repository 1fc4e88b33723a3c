// Stage timing of the controller pipelines (Table IV): shared by Controller and
// WholeBodyController (both impl headers end up in one translation unit of a header-only build).
#pragma once

#include <chrono>

namespace mcpc::detail {

using Clock = std::chrono::steady_clock;

/// Duration from a to b [us].
inline double micros(Clock::time_point a, Clock::time_point b) noexcept {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

}  // namespace mcpc::detail
