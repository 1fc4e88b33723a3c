// Runs a motion (motion/ContactSequence + reference rules) through the control pipeline on the
// centroidal closed-loop plant: the paper's scenarios at the centroidal level (Sec. V).
//
// Each cycle: C^d(t) from the sequence (moving contacts re-posed), limb targets from the
// sequence (contact poses or swing samples), r^a and F/T readings from the plant,
// Controller::update(), the desired limb wrenches applied at the contact frames. Every applied
// wrench is checked against its contact cone, and a log sample is recorded for the plots.
// Not real-time code (it logs into vectors); the controller it drives is.
#pragma once

#include "mcpc/config/abi.hpp"

#include <string>
#include <vector>

#include "mcpc/contact/contact.hpp"
#include "mcpc/control/controller.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/motion/to_contact.hpp"
#include "mcpc/sim/centroidal_plant.hpp"

namespace mcpc::sim {

/// ZMP [m] of a wrench [f; n] (moment about `point`) on the horizontal plane z = height:
/// the point of that plane about which the horizontal moment vanishes. NaN if f_z <= 0.
Vector3d zmp_on_plane(const Vector6d& wrench, const Vector3d& point, double height) noexcept;

/// Distance of the wrench `local` a contact applies (its frame, moment about its origin) to the
/// contact's cone, relative to max(1 N, |local|) [-]: what ScenarioResult::max_cone_distance_rel
/// takes the maximum of. NaN for a non-finite wrench (it is in no cone). `solver` as for
/// Contact::cone_distance.
double relative_cone_distance(const contact::Contact& c, const Vector6d& local,
                              contact::NnlsSolver& solver) noexcept;

/// Signed distance [m] of point (x, y) to the convex hull of `points` (x, y): positive inside.
double signed_distance_to_hull(const std::vector<Vector3d>& points, const Vector3d& p);

struct ScenarioOptions {
  ControllerParams controller;       ///< pipeline parameters (Tables I-III by default)
  CentroidalPlantParams plant;       ///< plant (ideal by default)
  double push_time = -1.0;           ///< [s]; < 0: no push
  Vector3d push = Vector3d::Zero();  ///< CoM velocity change of the push [m/s]
  /// When true (or for a motion marked centroidal_only, the cartwheel), the "actual" state is the
  /// desired one: centroidal trajectory generation only, no plant.
  bool trajectory_only = false;
  double extra_time = 1.0;                         ///< simulated time after the motion's end [s]
  static constexpr double kMaxExtraTime = 3600.0;  ///< [s]

  /// Throws std::invalid_argument ("ScenarioOptions.<field> = <value>: must be <rule>") for a
  /// non-finite push or push time, or extra_time outside [0, kMaxExtraTime].
  void validate() const;
};

/// The options the paper uses for a motion: Tables I-III with what the motion declares in its
/// file (motion::Motion::controller: the ladder's feedback and hand damping, the wall's hand
/// damping, explicit gains; sim::apply_controller_settings), never anything keyed to its name.
/// Because the centroidal plant is a free rigid body, nothing but the feedback holds its
/// orientation (on the robot the IK's base-orientation task does, with Table III's
/// K_PA = K_DA = 0), so a motion whose angular gains are zero gets the ladder set's 1000 / 333.
ScenarioOptions paper_scenario_options(const motion::Motion& motion);

/// Eigen's fixed-size types are not zeroed by value-initialization ({}): use this for arrays.
inline std::array<Vector6d, kMaxLimbs> zero_wrenches() noexcept {
  std::array<Vector6d, kMaxLimbs> a;
  a.fill(Vector6d::Zero());
  return a;
}

/// One cycle of the log (what the plots show).
struct ScenarioSample {
  double t = 0.0;
  Vector3d com_ref = Vector3d::Zero(), com_planned = Vector3d::Zero();
  Vector3d com_desired = Vector3d::Zero(), com_actual = Vector3d::Zero();
  Vector3d euler_ref = Vector3d::Zero(), euler_planned = Vector3d::Zero();
  Vector3d euler_actual = Vector3d::Zero();
  Vector6d planned_wrench = Vector6d::Zero();    ///< w-bar^p [N, N m]
  Vector6d projected_wrench = Vector6d::Zero();  ///< w-bar^p'
  Vector6d desired_wrench = Vector6d::Zero();    ///< w-bar^d
  /// ZMPs on the plane of the feet in contact (NaN without a foot contact): from w^p, w^p',
  /// the distributed w^d and the applied (actual) wrenches.
  Vector3d zmp_planned = Vector3d::Zero(), zmp_projected = Vector3d::Zero();
  Vector3d zmp_desired = Vector3d::Zero(), zmp_actual = Vector3d::Zero();
  /// Signed distance of the projected ZMP to the support polygon with inner margins, and of the
  /// planned ZMP to the polygon without margins [m] (positive inside; NaN without feet).
  double zmp_projected_margin = 0.0, zmp_planned_margin = 0.0;
  unsigned contact_mask = 0;
  std::array<Vector6d, kMaxLimbs> limb_desired = zero_wrenches();  ///< w_i^d in the limb-end frame
  std::array<Vector6d, kMaxLimbs> limb_actual =
      zero_wrenches();  ///< measured w_i^a in the limb-end frame
  StageTimes times;
  ControllerStatus status = ControllerStatus::kOk;
};

struct ScenarioResult {
  std::string name;
  int steps = 0;
  int not_ok = 0;                      ///< cycles whose status was not kOk
  int sensor_faults = 0;               ///< cycles whose HAL readings failed validation
  double max_tracking_error = 0.0;     ///< max |c^a - c^d| [m] (NaN if any cycle's is NaN)
  double final_reference_error = 0.0;  ///< |c^a - c^ref| at the end [m]
  /// Worst relative_cone_distance() of an applied wrench over the run (NaN if any is NaN).
  double max_cone_distance_rel = 0.0;
  double min_zmp_projected_margin = 0.0;  ///< min signed distance (see ScenarioSample)
  double min_zmp_planned_margin = 0.0;
  StageTimes median_times, max_times;  ///< per stage over the run [us]
  std::vector<ScenarioSample> log;
};

/// Simulates `motion` from its start to its end + extra_time at the controller's period.
ScenarioResult run_scenario(const motion::Motion& motion, const ScenarioOptions& options);

/// Writes the log as CSV (one row per cycle; header names the columns). Throws on I/O errors.
void write_csv(const ScenarioResult& result, const std::string& path);

/// Prints a Table IV-style timing summary (median and max per stage) to stdout.
void print_timing_table(const ScenarioResult& result);

}  // namespace mcpc::sim
