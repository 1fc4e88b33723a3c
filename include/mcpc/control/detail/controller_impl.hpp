#pragma once
#include "mcpc/control/controller.hpp"
#include "mcpc/control/detail/timing.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/config/simd.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc {

namespace detail {

// Sum of x * 0 over every entry: 0 when all are finite, NaN otherwise (inf * 0 and NaN * 0 are
// NaN). Branch-free, so checking every result of a cycle costs a multiply-add per value.
template <typename Derived>
double nan_probe(const Eigen::MatrixBase<Derived>& m) noexcept {
  return (m.array() * 0.0).sum();
}

// Integrates one period with the acceleration varying linearly from a0 to a1 (the shape of the
// planner's constant-jerk step, so an unchanged projection reproduces r^p exactly).
MCPC_INLINE void integrate_linear_acceleration(Vector3d& p, Vector3d& v, Vector3d& a,
                                               const Vector3d& a1, double dt) noexcept {
  p += v * dt + (a / 3.0 + a1 / 6.0) * dt * dt;
  v += 0.5 * (a + a1) * dt;
  a = a1;
}

// Runs `check` and prefixes its std::invalid_argument with the ControllerParams member it is
// about ("ControllerParams.planner: CentroidalPlannerParams: invalid mass = 0"): the components
// name their own fields, this names where they sit (and which of the two solvers it is).
template <typename Check>
void within(const char* member, Check&& check) {
  try {
    check();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("ControllerParams.") + member + ": " + e.what());
  }
}

// The planner, whose gains can still fail after validate() (a Riccati equation without a usable
// solution, e.g. mass = 1e12): the error names the planner fields, and here the member.
MCPC_INLINE CentroidalPlanner make_planner(const CentroidalPlannerParams& p) {
  try {
    return CentroidalPlanner(p);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("ControllerParams.planner: ") + e.what());
  }
}

}  // namespace detail
using namespace detail;

MCPC_COLD MCPC_INLINE void ControllerParams::validate() const {
  within("planner", [&] { planner.validate(); });
  within("feedback", [&] { feedback.validate(); });
  within("damping", [&] { damping.validate(); });
  within("projection", [&] { projection.validate(); });
  within("distribution", [&] { distribution.validate(); });
  constexpr const char* kOwner = "ControllerParams";
  param::all_non_negative(kOwner, "com_integral_gain", com_integral_gain, "N/(m s)");
  param::non_negative(kOwner, "com_integral_limit", com_integral_limit, "N");
  // +inf turns the two divergence checks off.
  param::above_zero(kOwner, "max_com_divergence", max_com_divergence, "m");
  param::above_zero(kOwner, "max_attitude_divergence", max_attitude_divergence, "rad");
  // A fraction of the planned wrench; 1 turns the check off.
  param::in_open_closed(kOwner, "max_projection_residual", max_projection_residual, 0.0, 1.0);
}

MCPC_INLINE Controller::Controller(const ControllerParams& params)
    : params_((params.validate(), params)),
      planner_(make_planner(params.planner)),
      projector_(params.projection),
      distributor_(params.distribution),
      feedback_(params.feedback),
      damping_(params.damping) {
  for (Matrix3d& r : checked_rotation_)
    r.setConstant(std::numeric_limits<double>::quiet_NaN());
}

MCPC_INLINE void Controller::set_mass(double mass) {
  planner_.set_mass(mass);
  params_.planner.mass = mass;
}

MCPC_INLINE bool Controller::reset(const CentroidalState& initial, double t0) noexcept {
  // The planner starts from (c, alpha) and the feedback compares rotations and rates: all of
  // it must be finite and describe one orientation. 1e-6 is the tolerance of is_rotation().
  const char* why = nullptr;
  if (!std::isfinite(t0)) {
    why = "reset(): t0 is not finite";
  } else if (!initial.all_finite()) {
    why = "reset(): the initial state is not finite";
  } else if (!so3::is_rotation(initial.rotation)) {
    why = "reset(): initial.rotation is not a rotation matrix";
  } else if ((so3::from_euler_zyx(initial.euler) - initial.rotation).norm() > 1e-6) {
    why = "reset(): initial.euler and initial.rotation are different orientations";
  } else if ((euler_zyx_rates_to_angular_velocity(initial.euler, initial.euler_rate) -
              initial.angular_velocity)
                 .norm() > 1e-6 * (1.0 + initial.angular_velocity.norm())) {
    why = "reset(): initial.euler_rate and initial.angular_velocity disagree";
  }
  if (why != nullptr) {
    initialized_ = false;
    not_initialized_ = why;
    out_.status = ControllerStatus::kNotInitialized;
    out_.message = why;
    return false;
  }
  CentroidalPlanState s;
  s.com = initial.com;
  s.com_vel = initial.com_velocity;
  s.euler = initial.euler;
  s.euler_rate = initial.euler_rate;
  if (!planner_.reset(s, t0)) {  // beyond kMaxPlanMagnitude (a velocity of 1e200 m/s)
    why = "reset(): the planner refused the initial state (beyond kMaxPlanMagnitude)";
    initialized_ = false;
    not_initialized_ = why;
    out_.status = ControllerStatus::kNotInitialized;
    out_.message = why;
    return false;
  }
  reset_time_ = t0;
  align_euler_ = true;
  desired_ = s;
  com_integral_.setZero();
  damping_.reset();
  projector_.reset_warm_start();
  distributor_.reset_warm_start();
  out_ = ControllerOutput{};
  out_.status = ControllerStatus::kOk;
  out_.message = "ok";
  out_.time = t0;
  out_.planned = s;
  out_.desired = initial;
  initialized_ = true;
  return true;
}

MCPC_INLINE bool Controller::reset(const CentroidalState& initial,
                                   const CentroidalReferenceSource& references,
                                   double t0) noexcept {
  if (!reset(initial, t0)) return false;
  pull_references(references);
  return true;
}

MCPC_INLINE void Controller::pull_references(const CentroidalReferenceSource& references) noexcept {
  while (planner_.needs_reference()) {
    const CentroidalReference r = references.reference(planner_.next_reference_time());
    if (align_euler_) {
      align_euler_ = false;
      constexpr double kTurn = 2.0 * 3.14159265358979323846;
      Vector3d shift = Vector3d::Zero();
      for (int i = 0; i < 3; ++i) {
        const double turns = std::round((r.euler(i) - desired_.euler(i)) / kTurn);
        if (std::isfinite(turns)) shift(i) = kTurn * turns;
      }
      if (!shift.isZero()) {
        desired_.euler += shift;
        out_.planned.euler += shift;
        out_.desired.euler += shift;
        planner_.reset(desired_, reset_time_);  // the same first sample time: r is still it
      }
    }
    planner_.push_reference(r);
  }
}

MCPC_INLINE bool Controller::warm_start(const contact::ContactSet& contacts) noexcept {
  if (!initialized_) return false;
  Vector6d w = Vector6d::Zero();
  w(2) = params_.planner.mass * kGravity;
  // The distribution needs no solve of its own: on a new layout update() seeds it from the
  // projection of the same cycle.
  return projector_.solve(contacts, w, out_.desired.com).status ==
         contact::WrenchStatus::kConverged;
}

MCPC_INLINE const char* Controller::check(const ControllerInput& in) noexcept {
  // Static texts, one per limb slot, so the message names the limb.
  static constexpr const char* kPose[kMaxLimbs] = {
      "input.limbs[0] desired pose is not finite", "input.limbs[1] desired pose is not finite",
      "input.limbs[2] desired pose is not finite", "input.limbs[3] desired pose is not finite",
      "input.limbs[4] desired pose is not finite", "input.limbs[5] desired pose is not finite",
      "input.limbs[6] desired pose is not finite", "input.limbs[7] desired pose is not finite"};
  static constexpr const char* kRotation[kMaxLimbs] = {
      "input.limbs[0].desired_rotation is not a rotation matrix",
      "input.limbs[1].desired_rotation is not a rotation matrix",
      "input.limbs[2].desired_rotation is not a rotation matrix",
      "input.limbs[3].desired_rotation is not a rotation matrix",
      "input.limbs[4].desired_rotation is not a rotation matrix",
      "input.limbs[5].desired_rotation is not a rotation matrix",
      "input.limbs[6].desired_rotation is not a rotation matrix",
      "input.limbs[7].desired_rotation is not a rotation matrix"};
  static constexpr const char* kWrench[kMaxLimbs] = {
      "input.limbs[0].measured_wrench is not finite",
      "input.limbs[1].measured_wrench is not finite",
      "input.limbs[2].measured_wrench is not finite",
      "input.limbs[3].measured_wrench is not finite",
      "input.limbs[4].measured_wrench is not finite",
      "input.limbs[5].measured_wrench is not finite",
      "input.limbs[6].measured_wrench is not finite",
      "input.limbs[7].measured_wrench is not finite"};
  if (in.contacts == nullptr) return "input.contacts is null";
  if (!in.actual.all_finite()) return "input.actual (r^a) is not finite";
  // A finite matrix that is not a rotation (0, 1e300 I) gave NaN wrenches, a -inf compliance
  // position and a NaN rotation, with kOk.
  if (!so3::is_rotation(in.actual.rotation)) {
    return "input.actual.rotation is not a rotation matrix";
  }
  for (int l = 0; l < params_.damping.num_limbs; ++l) {
    const std::size_t li_index = static_cast<std::size_t>(l);
    const ControllerLimbInput& li = in.limbs[li_index];
    if (!li.desired_position.allFinite()) return kPose[li_index];
    if (li.desired_rotation != checked_rotation_[li_index]) {  // never equal to NaN
      if (!so3::is_rotation(li.desired_rotation)) {            // also false for a non-finite matrix
        return li.desired_rotation.allFinite() ? kRotation[li_index] : kPose[li_index];
      }
      checked_rotation_[li_index] = li.desired_rotation;
    }
    if (!li.measured_wrench.allFinite()) return kWrench[li_index];
  }
  return nullptr;
}

MCPC_INLINE const ControllerOutput& Controller::update(
    const ControllerInput& in, const CentroidalReferenceSource& references) noexcept {
  return update_with(in, &references, nullptr);
}

MCPC_INLINE const ControllerOutput& Controller::update(const ControllerInput& in,
                                                       CentroidalPlanSource& plans) noexcept {
  return update_with(in, nullptr, &plans);
}

MCPC_INLINE const ControllerOutput& Controller::update_with(
    const ControllerInput& in, const CentroidalReferenceSource* references,
    CentroidalPlanSource* plans) noexcept {
  const Clock::time_point t_start = Clock::now();
  if (!initialized_) {
    out_.status = ControllerStatus::kNotInitialized;
    out_.message = not_initialized_;
    return out_;
  }
  if (const char* why = check(in)) {
    out_.status = ControllerStatus::kInvalidInput;
    out_.message = why;
    return out_;
  }
  // 1. Newly visible horizon samples.
  if (references != nullptr) pull_references(*references);
  const Clock::time_point t_ref = Clock::now();
  // 2. Preview control: r^p and w^p.
  const PlannerOutput& plan = preview_stage(references, plans);
  const Clock::time_point t_plan = Clock::now();
  // 3. Projection about c^p: w-bar^p' straight into the feedback's input.
  Vector6d& projected = feedback_in_.projected_resultant_wrench;
  const contact::WrenchResult& proj = projection_stage(*in.contacts, plan, projected);
  const Clock::time_point t_proj = Clock::now();
  // 4. r^d and 5. centroidal feedback. The state before them is what a cycle with a non-finite
  // result rolls back to (below).
  const CentroidalPlanState previous_desired = desired_;
  const Vector3d previous_integral = com_integral_;
  bool plan_infeasible = false;
  const CentroidalState& r_d = desired_stage(proj, projected, plan_infeasible);
  const CentroidalFeedbackOutput fb = feedback_stage(in, r_d, projected);
  const Clock::time_point t_fb = Clock::now();
  // 6. Distribution about c^a (or c^d).
  const contact::WrenchResult& dist = distribution_stage(in, r_d, fb, proj);
  const Clock::time_point t_dist = Clock::now();
  // 7. Damping control per limb.
  const DampedLimbs damped = damping_stage(in, r_d, fb, dist);
  const Clock::time_point t_end = Clock::now();
  out_.times.reference = micros(t_start, t_ref);
  out_.times.preview = micros(t_ref, t_plan);
  out_.times.projection = micros(t_plan, t_proj);
  out_.times.feedback = micros(t_proj, t_fb);
  out_.times.distribution = micros(t_fb, t_dist);
  out_.times.damping = micros(t_dist, t_end);
  out_.times.total = micros(t_start, t_end);
  out_.time = plan.time;

  // A finite but enormous input (a 1e300 m/s CoM velocity) can overflow a stage. Nothing
  // non-finite is passed on or kept: the cycle is rolled back (r^d, the integral term and the
  // limb displacements as before it) and the previous output is held.
  if (!damped.finite) {
    roll_back(previous_desired, previous_integral, damped.previous_displacement);
    out_.status = ControllerStatus::kDegraded;
    out_.message =
        "non-finite result (an input too large for double precision?): r^d, limb displacements "
        "and the previous output held";
    return out_;
  }
  write_output(plan, proj, projected, r_d, fb, dist, damped);
  const char* problem =
      first_problem(in, plan, proj, plan_infeasible, r_d, fb, dist, damped.status);
  out_.status = problem != nullptr ? ControllerStatus::kDegraded : ControllerStatus::kOk;
  out_.message = problem != nullptr ? problem : "ok";
  return out_;
}

MCPC_ALWAYS_INLINE const PlannerOutput& Controller::preview_stage(
    const CentroidalReferenceSource* references, CentroidalPlanSource* plans) noexcept {
  // Preview control, eq. (5): r^p and w^p (moment about c^p); or the plan source's plan from r^d
  // over this period.
  if (references != nullptr) return planner_.update();
  source_plan_ = plans->plan(out_.time, params_.planner.control_dt, desired_);
  return source_plan_;
}

MCPC_ALWAYS_INLINE const contact::WrenchResult& Controller::projection_stage(
    const contact::ContactSet& contacts, const PlannerOutput& plan, Vector6d& projected) noexcept {
  // Projection, eq. (9)-(10), about c^p: w-bar^p' = G lambda - [m g; 0].
  const contact::WrenchResult& proj =
      projector_.solve(contacts, plan.contact_wrench, plan.planned.com);
  projected = proj.resultant;
  projected(2) -= params_.planner.mass * kGravity;
  return proj;
}

MCPC_ALWAYS_INLINE const CentroidalState& Controller::desired_stage(
    const contact::WrenchResult& proj, Vector6d& projected, bool& plan_infeasible) noexcept {
  // r^d: integrate eq. (1) over the period with the projected wrench (under approximation (6)
  // in Euler coordinates, like eq. 7), then continue the plan from r^d.
  // If the projection could not run (non-finite plan, contact capacity exceeded) its zero
  // wrench would make r^d fall freely: hold r^d (at rest) instead and report it. The same when
  // the contacts cannot produce the plan (residual above max_projection_residual of w^p): the
  // projected wrench then has little to do with the plan, and integrating it let r^d run away
  // from the contacts (tens of metres for a CoM reference beyond the sole).
  // No contact at all (an empty contact set) is the same: the motion layer never plans a flight
  // phase, and falling freely (0.19 m in 0.2 s) with kOk hid the missing contacts.
  using contact::WrenchStatus;
  const double m = params_.planner.mass;
  const double dt = params_.planner.control_dt;
  const bool projection_failed = proj.status == WrenchStatus::kInvalidInput ||
                                 proj.status == WrenchStatus::kCapacityExceeded ||
                                 proj.status == WrenchStatus::kNoContact;
  plan_infeasible = !projection_failed && proj.relative_residual > params_.max_projection_residual;
  if (projection_failed || plan_infeasible) {
    projected.setZero();
    desired_.com_vel.setZero();
    desired_.com_acc.setZero();
    desired_.euler_rate.setZero();
    desired_.euler_acc.setZero();
  } else {
    const Vector3d acc_lin = projected.head<3>() / m;
    const Vector3d acc_ang = projected.tail<3>().cwiseQuotient(params_.planner.inertia);
    integrate_linear_acceleration(desired_.com, desired_.com_vel, desired_.com_acc, acc_lin, dt);
    integrate_linear_acceleration(desired_.euler, desired_.euler_rate, desired_.euler_acc, acc_ang,
                                  dt);
  }
  planner_.set_state(desired_);
  // Straight into the feedback's input, where the later stages read it.
  feedback_in_.desired = CentroidalState::from_euler(desired_.com, desired_.com_vel, desired_.euler,
                                                     desired_.euler_rate);
  return feedback_in_.desired;
}

MCPC_ALWAYS_INLINE CentroidalFeedbackOutput Controller::feedback_stage(
    const ControllerInput& in, const CentroidalState& r_d, const Vector6d& projected) noexcept {
  // Centroidal feedback, eq. (11)-(12).
  CentroidalFeedbackOutput fb;
  if (params_.feedback_enabled) {
    // r^d and w-bar^p' are already in feedback_in_ (desired_stage, projection_stage).
    feedback_in_.actual = in.actual;
    fb = feedback_.update(feedback_in_);
    if (fb.status == FeedbackStatus::kOk) {
      const double lim = params_.com_integral_limit;
      const double dt = params_.planner.control_dt;
      com_integral_ += params_.com_integral_gain.cwiseProduct(r_d.com - in.actual.com) * dt;
      com_integral_ = com_integral_.cwiseMax(-lim).cwiseMin(lim);
      fb.delta_wrench.head<3>() += com_integral_;
      fb.desired_resultant_wrench.head<3>() += com_integral_;
    }
  } else {
    fb.desired_resultant_wrench = projected;
  }
  return fb;
}

MCPC_ALWAYS_INLINE const contact::WrenchResult& Controller::distribution_stage(
    const ControllerInput& in, const CentroidalState& r_d, const CentroidalFeedbackOutput& fb,
    const contact::WrenchResult& proj) noexcept {
  // Distribution, eq. (13)-(14), about c^a (or c^d).
  const contact::ContactSet& contacts = *in.contacts;
  const Vector3d point = params_.distribute_about_actual_com ? in.actual.com : r_d.com;
  Vector6d w_d = fb.desired_resultant_wrench;
  w_d(2) += params_.planner.mass * kGravity;
  // At a contact switch the distribution starts from the support the projection has just found
  // on the new contacts (the same set, nearly the same wrench) instead of mapping its own last
  // one: 1-2 Newton steps instead of 3-5 on the ladder's switches.
  if (!distributor_.same_layout(contacts)) distributor_.warm_start_from(proj);
  return distributor_.solve(contacts, w_d, point);
}

MCPC_ALWAYS_INLINE Controller::DampedLimbs Controller::damping_stage(
    const ControllerInput& in, const CentroidalState& r_d, const CentroidalFeedbackOutput& fb,
    const contact::WrenchResult& dist) noexcept {
  // Damping control, eq. (15)-(16), per limb in its desired limb-end frame.
  const contact::ContactSet& contacts = *in.contacts;
  const int num_limbs = params_.damping.num_limbs;
  damping_in_.dt = params_.planner.control_dt;
  DampedLimbs damped;
  std::array<Vector6d, kMaxLimbs>& limb_world = damped.limb_world;
  // Every value the output carries, except those bounded by construction: rotations built from
  // finite angles (from_euler, R^d exp(dr)) and a rotation of a checked vector (the local limb
  // wrench has the norm of the world one).
  double probe = nan_probe(r_d.com) + nan_probe(r_d.com_velocity) + nan_probe(r_d.euler) +
                 nan_probe(r_d.euler_rate) + nan_probe(r_d.angular_velocity) +
                 nan_probe(desired_.com_acc) + nan_probe(fb.delta_wrench) +
                 nan_probe(fb.desired_resultant_wrench) + nan_probe(dist.resultant);
  for (int l = 0; l < num_limbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const ControllerLimbInput& lin = in.limbs[li];
    DampingLimbInput& d = damping_in_.limbs[li];
    const contact::Contact* c = contacts.find(l);
    // A distribution entry only for a limb of this cycle's C^d (a stale or mismatched solution
    // never dereferences a missing contact: found by fuzz_controller under UBSan).
    const contact::ContactWrench* cw = c != nullptr ? dist.find(l) : nullptr;
    d.in_contact = c != nullptr;
    d.desired_position = lin.desired_position;
    d.desired_rotation = lin.desired_rotation;
    d.measured_wrench = lin.measured_wrench;
    damped.num_contacts += d.in_contact ? 1 : 0;
    if (cw != nullptr) {
      // Moment from the contact origin to the limb-end origin, relative vectors only.
      limb_world[li] = shift_moment(cw->world, c->position(), lin.desired_position);
      d.desired_wrench.head<3>() = mat3t_vec(lin.desired_rotation, limb_world[li].data());
      d.desired_wrench.tail<3>() = mat3t_vec(lin.desired_rotation, limb_world[li].data() + 3);
    } else {
      limb_world[li].setZero();
      d.desired_wrench.setZero();
    }
    probe += nan_probe(limb_world[li]);
    damped.previous_displacement[li] = damping_.displacement(l);
  }
  const DampingOutput& damping_out = damping_.update(damping_in_);
  damped.status = damping_out.status;
  for (int l = 0; l < num_limbs; ++l) {
    const DampingLimbOutput& dl = damping_out.limbs[static_cast<std::size_t>(l)];
    probe += nan_probe(dl.compliance_position);
  }
  damped.finite = probe == 0.0;
  return damped;
}

MCPC_ALWAYS_INLINE void Controller::roll_back(
    const CentroidalPlanState& previous_desired, const Vector3d& previous_integral,
    const std::array<Vector6d, kMaxLimbs>& previous_displacement) noexcept {
  desired_ = previous_desired;
  planner_.set_state(desired_);
  com_integral_ = previous_integral;
  for (int l = 0; l < params_.damping.num_limbs; ++l) {
    damping_.set_displacement(l, previous_displacement[static_cast<std::size_t>(l)]);
  }
}

MCPC_ALWAYS_INLINE void Controller::write_output(
    const PlannerOutput& plan, const contact::WrenchResult& proj, const Vector6d& projected,
    const CentroidalState& r_d, const CentroidalFeedbackOutput& fb,
    const contact::WrenchResult& dist, const DampedLimbs& damped) noexcept {
  for (int l = 0; l < params_.damping.num_limbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    ControllerLimbOutput& lo = out_.limbs[li];
    lo.in_contact = damping_in_.limbs[li].in_contact;
    lo.desired_wrench_world = damped.limb_world[li];
    lo.desired_wrench_local = damping_in_.limbs[li].desired_wrench;
    lo.compliance_position = damping_.output().limbs[li].compliance_position;
    lo.compliance_rotation = damping_.output().limbs[li].compliance_rotation;
  }
  out_.planned = plan.planned;
  out_.desired = r_d;
  out_.desired_com_acceleration = desired_.com_acc;
  out_.planned_wrench = plan.resultant_wrench;
  out_.projected_wrench = projected;
  out_.feedback_wrench = fb.delta_wrench;
  out_.desired_wrench = fb.desired_resultant_wrench;
  out_.distributed_wrench = dist.resultant;
  out_.distributed_wrench(2) -= params_.planner.mass * kGravity;
  out_.num_contacts = damped.num_contacts;
  out_.planner_status = plan.status;
  out_.projection_status = proj.status;
  out_.distribution_status = dist.status;
  out_.feedback_status = fb.status;
  out_.damping_status = damped.status;
  out_.projection_iterations = proj.iterations;
  out_.distribution_iterations = dist.iterations;
}

MCPC_ALWAYS_INLINE const char* Controller::first_problem(
    const ControllerInput& in, const PlannerOutput& plan, const contact::WrenchResult& proj,
    bool plan_infeasible, const CentroidalState& r_d, const CentroidalFeedbackOutput& fb,
    const contact::WrenchResult& dist, DampingStatus damping_status) const noexcept {
  using contact::WrenchStatus;
  // r^a against r^d (ControllerParams::max_com_divergence, max_attitude_divergence): the
  // estimate of a robot that is falling, or whose encoders or IMU are off, is not a kOk cycle
  // even though every stage ran. First: nothing else matters as much.
  const bool com_diverged = !((in.actual.com - r_d.com).norm() <= params_.max_com_divergence);
  const bool attitude_diverged = !(so3::log(mat3_mat3t(r_d.rotation, in.actual.rotation)).norm() <=
                                   params_.max_attitude_divergence);

  // The first problem in pipeline order, each status with its own text.
  const char* problem = nullptr;
  if (com_diverged) {
    problem =
        "r^a diverges from r^d: |c^a - c^d| > max_com_divergence (the robot is falling, or an "
        "encoder or the IMU is off)";
  } else if (attitude_diverged) {
    problem =
        "r^a diverges from r^d: base attitude off R^d by more than max_attitude_divergence (the "
        "robot turned on its contacts, or the IMU is off)";
  } else if (plan.status == PlannerStatus::kInvalidReference) {
    problem = "planner: non-finite reference sample replaced by the newest valid one";
  } else if (plan.status == PlannerStatus::kOutOfRange) {
    problem = "planner: the step would leave kMaxPlanMagnitude (or not be finite), r^p held";
  } else if (plan.status != PlannerStatus::kOk) {
    problem = "planner: reference starved (newest sample held)";
  } else if (proj.status == WrenchStatus::kNoContact) {
    problem = "projection (eq. 9): input.contacts is empty, nothing can carry the robot: r^d held";
  } else if (proj.status == WrenchStatus::kCapacityExceeded) {
    problem =
        "projection (eq. 9): the contact set exceeds projection.max_contacts or "
        "max_generators, r^d held";
  } else if (proj.status == WrenchStatus::kInvalidInput) {
    problem = "projection (eq. 9): invalid input (non-finite or too large plan), r^d held";
  } else if (plan_infeasible) {
    problem =
        "projection (eq. 9): the contacts cannot produce the plan (residual above "
        "max_projection_residual of w^p), r^d held";
  } else if (proj.status == WrenchStatus::kIterationLimit) {
    problem = "projection (eq. 9): iteration limit, the best feasible wrench is used";
  } else if (proj.status == WrenchStatus::kInaccurate) {
    problem =
        "projection (eq. 9): the solver could not certify its solution (precision exhausted: "
        "badly scaled weights?), the best feasible wrench is used";
  } else if (dist.status == WrenchStatus::kCapacityExceeded) {
    problem =
        "distribution (eq. 13): the contact set exceeds distribution.max_contacts or "
        "max_generators, zero limb wrenches";
  } else if (dist.status == WrenchStatus::kInvalidInput) {
    problem =
        "distribution (eq. 13): invalid input (non-finite or too large desired wrench), zero "
        "limb wrenches";
  } else if (dist.status == WrenchStatus::kIterationLimit) {
    problem = "distribution (eq. 13): iteration limit, the best feasible wrenches are used";
  } else if (dist.status == WrenchStatus::kInaccurate) {
    problem =
        "distribution (eq. 13): the solver could not certify its solution (precision "
        "exhausted: badly scaled weights?), the best feasible wrenches are used";
  } else if (fb.status != FeedbackStatus::kOk) {
    problem = "feedback: non-finite input";
  } else if (damping_status == DampingStatus::kNonFiniteResult) {
    problem = "damping control: the update would not be finite, displacement held";
  } else if (damping_status != DampingStatus::kOk) {
    problem = "damping control: invalid input, displacement held";
  }
  return problem;
}

}  // namespace mcpc
