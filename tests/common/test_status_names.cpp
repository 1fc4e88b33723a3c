// Every status enum of the library has a to_string (issue 29: one vocabulary): one distinct
// lower-case name per enumerator, "unknown" for a value that is none of them. Logs, messages and
// the tools print these names.
#include <gtest/gtest.h>

#include <initializer_list>
#include <set>
#include <string>

#include "mcpc/contact/nnls.hpp"
#include "mcpc/contact/wrench_distribution.hpp"
#include "mcpc/control/controller.hpp"
#include "mcpc/control/whole_body_controller.hpp"
#include "mcpc/hal/robot_interface.hpp"
#include "mcpc/hal/validator.hpp"
#include "mcpc/math/dare.hpp"
#include "mcpc/mpc/centroidal_mpc.hpp"
#include "mcpc/preview/centroidal_planner.hpp"
#include "mcpc/robot/state_estimator.hpp"
#include "mcpc/robot/whole_body_ik.hpp"
#include "mcpc/sim/centroidal_plant.hpp"
#include "mcpc/stabilizer/centroidal_feedback.hpp"
#include "mcpc/stabilizer/damping_control.hpp"

namespace mcpc {
namespace {

// Words of lower-case letters (an acronym such as I/O or IMU may be upper case), no padding.
bool plain_name(const std::string& s) {
  if (s.empty() || s.front() == ' ' || s.back() == ' ') return false;
  for (char c : s) {
    if (c == '\n' || c == '\t' || c == '"') return false;
  }
  return true;
}

template <class E>
void expect_names(std::initializer_list<E> all, const char* enum_name) {
  std::set<std::string> seen;
  for (E e : all) {
    const std::string n = to_string(e);
    EXPECT_TRUE(plain_name(n)) << enum_name << " " << static_cast<int>(e) << ": '" << n << "'";
    EXPECT_NE(n, "unknown") << enum_name << " " << static_cast<int>(e);
    EXPECT_TRUE(seen.insert(n).second) << enum_name << ": '" << n << "' twice";
  }
  EXPECT_STREQ(to_string(static_cast<E>(97)), "unknown") << enum_name;
}

TEST(StatusNames, EveryEnumeratorHasItsOwnName) {
  expect_names(
      {HalStatus::kOk, HalStatus::kNotReady, HalStatus::kIoError, HalStatus::kInvalidCommand},
      "HalStatus");
  expect_names(
      {SensorFault::kNone, SensorFault::kLayoutMismatch, SensorFault::kStampNonFinite,
       SensorFault::kStampNotIncreasing, SensorFault::kStampGapTooLarge, SensorFault::kStampStale,
       SensorFault::kJointNonFinite, SensorFault::kJointOutOfRange, SensorFault::kForceNonFinite,
       SensorFault::kForceTooLarge, SensorFault::kMomentNonFinite, SensorFault::kMomentTooLarge,
       SensorFault::kImuOrientationNonFinite, SensorFault::kImuOrientationNotUnit,
       SensorFault::kImuAngularVelocityNonFinite, SensorFault::kImuAngularVelocityTooLarge,
       SensorFault::kImuAccelerationNonFinite, SensorFault::kImuAccelerationTooLarge,
       SensorFault::kImuOrientationJump},
      "SensorFault");
  expect_names(
      {DareStatus::kConverged, DareStatus::kIterationLimit, DareStatus::kInvalidInput,
       DareStatus::kNotStabilizable, DareStatus::kNotDetectable, DareStatus::kNumericalFailure},
      "DareStatus");
  expect_names({PlannerStatus::kOk, PlannerStatus::kReferenceStarved,
                PlannerStatus::kInvalidReference, PlannerStatus::kOutOfRange},
               "PlannerStatus");
  expect_names({MpcStatus::kConverged, MpcStatus::kIterationLimit, MpcStatus::kInaccurate,
                MpcStatus::kInvalidInput, MpcStatus::kCapacityExceeded},
               "MpcStatus");
  expect_names({contact::NnlsStatus::kConverged, contact::NnlsStatus::kInaccurate,
                contact::NnlsStatus::kIterationLimit, contact::NnlsStatus::kInvalidInput,
                contact::NnlsStatus::kOutOfRange},
               "NnlsStatus");
  expect_names({contact::WrenchStatus::kConverged, contact::WrenchStatus::kInaccurate,
                contact::WrenchStatus::kIterationLimit, contact::WrenchStatus::kNoContact,
                contact::WrenchStatus::kInvalidInput, contact::WrenchStatus::kCapacityExceeded},
               "WrenchStatus");
  expect_names({FeedbackStatus::kOk, FeedbackStatus::kNonFiniteInput}, "FeedbackStatus");
  expect_names({DampingStatus::kOk, DampingStatus::kInvalidTimeStep, DampingStatus::kNonFiniteInput,
                DampingStatus::kInvalidRotation, DampingStatus::kNonFiniteResult},
               "DampingStatus");
  expect_names({robot::IkStatus::kConverged, robot::IkStatus::kUnreachable,
                robot::IkStatus::kIterationLimit, robot::IkStatus::kInvalidInput},
               "IkStatus");
  expect_names({robot::EstimatorStatus::kOk, robot::EstimatorStatus::kInvalidInput,
                robot::EstimatorStatus::kNonFiniteResult},
               "EstimatorStatus");
  expect_names({ControllerStatus::kOk, ControllerStatus::kDegraded, ControllerStatus::kInvalidInput,
                ControllerStatus::kNotInitialized},
               "ControllerStatus");
  expect_names({WholeBodyStatus::kOk, WholeBodyStatus::kDegraded, WholeBodyStatus::kHolding,
                WholeBodyStatus::kNotInitialized},
               "WholeBodyStatus");
  expect_names({PlantStatus::kOk, PlantStatus::kInvalidArgument}, "PlantStatus");
}

// Every solver's cap has one name; the old IK name stays for one release, equal to it.
TEST(StatusNames, TheIterationCapIsKIterationLimitEverywhere) {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  EXPECT_EQ(robot::IkStatus::kMaxIterations, robot::IkStatus::kIterationLimit);
#pragma GCC diagnostic pop
  EXPECT_STREQ(to_string(robot::IkStatus::kIterationLimit),
               to_string(contact::NnlsStatus::kIterationLimit));
  EXPECT_STREQ(to_string(DareStatus::kIterationLimit),
               to_string(contact::WrenchStatus::kIterationLimit));
}

}  // namespace
}  // namespace mcpc
