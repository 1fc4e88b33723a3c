// Uneven floors the controller does not know (paper Sec. V-B): the scene's foothold supports
// raised, lowered and tilted at random while the motion, and so the controller, keeps its nominal
// contacts. make_scene() applies it (SceneOptions::terrain, docs/mujoco.md "Uneven floors");
// run_humanoid() passes HumanoidSimOptions::terrain through. No MuJoCo types here.
#pragma once

#include <cstdint>
#include <string>

namespace mcpc::sim {

/// Rules (make_scene):
/// - A *foothold support* is a static support (an upward surface contact) used by a foot. Supports
///   that share one surface (the same plane, overlapping polygons: a foot stepping half a stride
///   within its last foothold) form one board and move together.
/// - Each board draws a raise dz ~ U[-height, height] of its centre (the mean of its contacts'
///   centres) and a rotation by theta ~ U[-tilt_deg, tilt_deg] about a horizontal axis through
///   that centre at azimuth phi ~ U[0, 180) deg, from SplitMix64 seeded with `seed`, one draw of
///   three numbers per board in the order of the motion's contacts (limb, then phase): the same
///   seed and motion give the same floor on any platform. A contact at distance r from its
///   board's centre moves vertically by at most height + r sin(tilt).
/// - Not moved: boards under a contact of the motion's start (the robot starts standing on its
///   nominal footholds; a board shared with a later contact stays nominal with it), supports
///   stacked above or below another support (ladder rungs), moving supports, hand-only supports,
///   walls and bars.
/// The floor plane follows (it lies at the lowest point of the foot supports' top faces).
struct TerrainOptions {
  std::uint64_t seed = 0;
  double height = 0.0;    ///< largest raise or drop of a board's centre [m], in [0, kMaxHeight]
  double tilt_deg = 0.0;  ///< largest tilt about a horizontal axis [deg], in [0, kMaxTiltDeg]

  /// Bounds: beyond them a board is a step or a slope (a motion of its own), not unevenness.
  static constexpr double kMaxHeight = 0.2;    ///< [m]
  static constexpr double kMaxTiltDeg = 30.0;  ///< [deg]

  /// height > 0 or tilt_deg > 0.
  bool enabled() const noexcept { return height > 0.0 || tilt_deg > 0.0; }
  /// Throws std::invalid_argument ("<owner>.height = <value>: must be in [0, 0.2] [m]", ...).
  void validate(const std::string& owner = "SceneOptions.terrain") const;
};

}  // namespace mcpc::sim
