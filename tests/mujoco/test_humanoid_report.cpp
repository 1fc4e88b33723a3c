// The report of a full-body run (src/mujoco/humanoid_report.cpp) without running one: the outcome
// of every combination of flags and figures, the summary JSON (valid JSON whatever the strings
// hold, null for non-finite figures, every key docs/mujoco.md lists) and the CSV log.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/stand_motion.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"

namespace mcpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A JSON syntax check (RFC 8259): one value and nothing after it. Returns "" when `s` is valid,
// else what is wrong and where.
class JsonChecker {
 public:
  explicit JsonChecker(const std::string& s) : s_(s) {}

  std::string check() {
    skip_space();
    if (!value()) return error_;
    skip_space();
    if (i_ != s_.size()) return at("text after the value");
    return "";
  }

 private:
  bool value() {
    skip_space();
    if (i_ >= s_.size()) return fail("end of text where a value is due");
    const char c = s_[i_];
    if (c == '{') return object();
    if (c == '[') return array();
    if (c == '"') return string();
    if (c == '-' || (c >= '0' && c <= '9')) return number();
    for (const char* w : {"true", "false", "null"}) {
      if (s_.compare(i_, std::string(w).size(), w) == 0) {
        i_ += std::string(w).size();
        return true;
      }
    }
    return fail("not a value");
  }

  bool object() {
    ++i_;
    skip_space();
    if (peek('}')) return ++i_, true;
    for (;;) {
      skip_space();
      if (!peek('"')) return fail("object key is not a string");
      if (!string()) return false;
      skip_space();
      if (!peek(':')) return fail("':' expected");
      ++i_;
      if (!value()) return false;
      skip_space();
      if (peek('}')) return ++i_, true;
      if (!peek(',')) return fail("',' or '}' expected");
      ++i_;
    }
  }

  bool array() {
    ++i_;
    skip_space();
    if (peek(']')) return ++i_, true;
    for (;;) {
      if (!value()) return false;
      skip_space();
      if (peek(']')) return ++i_, true;
      if (!peek(',')) return fail("',' or ']' expected");
      ++i_;
    }
  }

  bool string() {
    ++i_;
    while (i_ < s_.size()) {
      const unsigned char c = static_cast<unsigned char>(s_[i_]);
      if (c == '"') return ++i_, true;
      if (c < 0x20) return fail("control character in a string");
      if (c == '\\') {
        ++i_;
        if (i_ >= s_.size()) break;
        const char e = s_[i_];
        if (e == 'u') {
          for (int k = 1; k <= 4; ++k) {
            if (i_ + static_cast<std::size_t>(k) >= s_.size() ||
                !std::isxdigit(static_cast<unsigned char>(s_[i_ + static_cast<std::size_t>(k)]))) {
              return fail("bad \\u escape");
            }
          }
          i_ += 4;
        } else if (std::string("\"\\/bfnrt").find(e) == std::string::npos) {
          return fail("bad escape");
        }
      }
      ++i_;
    }
    return fail("unterminated string");
  }

  bool number() {
    const std::size_t start = i_;
    if (peek('-')) ++i_;
    if (peek('0')) {
      ++i_;
    } else if (!digits()) {
      return fail("digit expected");
    }
    if (peek('.')) {
      ++i_;
      if (!digits()) return fail("digit expected after '.'");
    }
    if (peek('e') || peek('E')) {
      ++i_;
      if (peek('+') || peek('-')) ++i_;
      if (!digits()) return fail("digit expected in the exponent");
    }
    return i_ > start;
  }

  bool digits() {
    const std::size_t start = i_;
    while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9')
      ++i_;
    return i_ > start;
  }

  bool peek(char c) const { return i_ < s_.size() && s_[i_] == c; }
  void skip_space() {
    while (i_ < s_.size() && std::string(" \t\n\r").find(s_[i_]) != std::string::npos)
      ++i_;
  }
  std::string at(const std::string& what) const {
    return what + " at " + std::to_string(i_) + ": ..." + s_.substr(i_ < 20 ? 0 : i_ - 20, 40);
  }
  bool fail(const std::string& what) {
    error_ = at(what);
    return false;
  }

  const std::string& s_;
  std::size_t i_ = 0;
  std::string error_;
};

std::string json_error(const std::string& s) { return JsonChecker(s).check(); }

TEST(HumanoidReport, TheJsonCheckerRejectsWhatIsNotJson) {
  EXPECT_EQ(json_error(R"({"a": [1, -2.5e3, true, null, "x\u00e9\n"], "b": {}})"), "");
  for (const char* bad : {R"({"a": nan})", R"({"a": inf})", "{\"a\": \"\x01\"}", R"({"a": 1,})",
                          R"({"a" 1})", R"({"a": "\q"})", R"({"a": 01})", R"({"a": 1} x)"}) {
    EXPECT_NE(json_error(bad), "") << bad;
  }
}

sim::HumanoidRunResult performed() {
  sim::HumanoidRunResult r;
  r.name = "walk";
  r.reached_end = true;
  r.max_tilt_deg = 1.0;
  r.final_com_error = 0.004;
  r.max_com_error = 0.01;
  r.max_estimate_error = 0.002;
  r.wrench_rms = {10.0, 11.0, 0.0, 0.0};
  r.update_p50 = 10.0;
  r.update_p99 = 20.0;
  r.update_max = 30.0;
  return r;
}

TEST(HumanoidReport, OutcomeOfEveryFlagAndFigure) {
  using sim::HumanoidOutcome;
  EXPECT_EQ(sim::humanoid_outcome(performed()), HumanoidOutcome::kPerformed);
  sim::HumanoidRunResult r = performed();
  r.fell = true;
  r.reached_end = false;
  EXPECT_EQ(sim::humanoid_outcome(r), HumanoidOutcome::kFell);
  r.diverged = true;  // a diverged run's fall means nothing: divergence first
  EXPECT_EQ(sim::humanoid_outcome(r), HumanoidOutcome::kDiverged);
  r = performed();
  r.reached_end = false;  // stopped early (holding, a fault) without falling
  EXPECT_EQ(sim::humanoid_outcome(r), HumanoidOutcome::kNotPerformed);
  // The CoM tolerance: inclusive at the bound, any NaN figure is not a performance.
  r = performed();
  r.final_com_error = 0.05;
  EXPECT_EQ(sim::humanoid_outcome(r), HumanoidOutcome::kPerformed);
  r.final_com_error = 0.0501;
  EXPECT_EQ(sim::humanoid_outcome(r), HumanoidOutcome::kNotPerformed);
  EXPECT_EQ(sim::humanoid_outcome(r, 0.06), HumanoidOutcome::kPerformed);
  double sim::HumanoidRunResult::*figures[] = {
      &sim::HumanoidRunResult::max_tilt_deg,  &sim::HumanoidRunResult::final_com_error,
      &sim::HumanoidRunResult::max_com_error, &sim::HumanoidRunResult::max_estimate_error,
      &sim::HumanoidRunResult::update_p50,    &sim::HumanoidRunResult::update_p99,
      &sim::HumanoidRunResult::update_max};
  for (double sim::HumanoidRunResult::*f : figures) {
    for (double bad : {kNaN, kInf}) {
      r = performed();
      r.*f = bad;
      EXPECT_EQ(sim::humanoid_outcome(r), HumanoidOutcome::kNotPerformed) << bad;
    }
  }
  for (std::size_t l = 0; l < r.wrench_rms.size(); ++l) {
    r = performed();
    r.wrench_rms[l] = kNaN;
    EXPECT_EQ(sim::humanoid_outcome(r), HumanoidOutcome::kNotPerformed) << l;
  }
  EXPECT_STREQ(sim::to_string(HumanoidOutcome::kPerformed), "performed");
  EXPECT_STREQ(sim::to_string(HumanoidOutcome::kFell), "fell");
  EXPECT_STREQ(sim::to_string(HumanoidOutcome::kNotPerformed), "not_performed");
  EXPECT_STREQ(sim::to_string(HumanoidOutcome::kDiverged), "diverged");
}

TEST(HumanoidReport, SummaryIsValidJsonWhateverItHolds) {
  sim::HumanoidRunResult r = performed();
  std::string all_bytes;
  for (int c = 1; c < 256; ++c)
    all_bytes += static_cast<char>(c);
  const std::vector<std::string> names = {
      "plain",
      "quote \" and backslash \\",
      "tab\tnewline\ncr\r del\x7f unit-separator\x1f",
      all_bytes,
      "\xc3\xa9t\xc3\xa9 \xe2\x82\xac \xf0\x9f\xa4\x96",  // valid UTF-8 passes through
      "\xc0\xaf \xed\xa0\x80 \xf4\x90\x80\x80 \xe2\x82",  // overlong, surrogate, > U+10FFFF, cut
  };
  for (const std::string& name : names) {
    r.name = name;
    r.fault_message = name;
    r.fell = true;
    r.fall_reason = name;
    r.diverged = true;
    r.diverged_reason = name;
    const std::string j = sim::humanoid_summary_json(r);
    EXPECT_EQ(json_error(j), "") << j;
  }
  r.name = "\xc3\xa9t\xc3\xa9";
  EXPECT_NE(sim::humanoid_summary_json(r).find("\"motion\": \"\xc3\xa9t\xc3\xa9\""),
            std::string::npos);
  // Each byte of an ill-formed sequence becomes U+FFFD: overlong (2 and 3 bytes), a UTF-16
  // surrogate, beyond U+10FFFF, a stray continuation byte, a sequence cut short.
  for (const char* bad : {"\xc0\xaf", "\xe0\x80\xaf", "\xed\xa0\x80", "\xf0\x80\x80\xaf",
                          "\xf4\x90\x80\x80", "\x80", "\xe2\x82"}) {
    r.name = bad;
    std::string expected = "\"motion\": \"";
    for (std::size_t k = 0; k < std::string(bad).size(); ++k)
      expected += "\\ufffd";
    EXPECT_NE(sim::humanoid_summary_json(r).find(expected + "\""), std::string::npos) << bad;
  }
  // Non-finite figures are null, never "nan" or "inf".
  r = performed();
  r.max_tilt_deg = kNaN;
  r.update_max = kInf;
  r.wrench_rms[1] = -kInf;
  const std::string j = sim::humanoid_summary_json(r);
  EXPECT_EQ(json_error(j), "") << j;
  EXPECT_NE(j.find("\"max_tilt_deg\": null"), std::string::npos) << j;
  EXPECT_NE(j.find("\"max\": null"), std::string::npos) << j;
  EXPECT_NE(j.find("\"right_foot\": null"), std::string::npos) << j;
  EXPECT_NE(j.find("\"outcome\": \"not_performed\""), std::string::npos) << j;
}

TEST(HumanoidReport, SummaryHasEveryDocumentedKey) {
  sim::HumanoidRunResult r = performed();
  std::string j = sim::humanoid_summary_json(r);
  for (const char* key : {"motion",
                          "outcome",
                          "fell",
                          "diverged",
                          "max_tilt_deg",
                          "final_com_error",
                          "max_com_error",
                          "max_estimate_error",
                          "wrench_rms",
                          "realtime_factor",
                          "update_us",
                          "p50",
                          "p99",
                          "max",
                          "sim_time",
                          "not_ok_cycles",
                          "holding_cycles",
                          "peak_normal_force",
                          "fault",
                          "degraded_cycles",
                          "first_message",
                          "grasps",
                          "engaged",
                          "slipped",
                          "missed",
                          "max_release_force",
                          "max_engage_distance",
                          "reversed",
                          "angular_momentum",
                          "projection_error",
                          "mpc",
                          "planner",
                          "centroidal",
                          "planner_us",
                          "control_p50_us",
                          "max_kkt_error",
                          "joint_limits"}) {
    EXPECT_NE(j.find("\"" + std::string(key) + "\": "), std::string::npos) << key;
  }
  EXPECT_NE(j.find("\"reversed\": []}"), std::string::npos) << j;
  r.grasps_reversed[3] = true;
  r.grasps_reversed[2] = true;
  EXPECT_NE(sim::humanoid_summary_json(r).find("\"reversed\": [\"left_hand\", \"right_hand\"]}"),
            std::string::npos);
  r.grasps_reversed = {};
  // The fall's and the divergence's details only when they happened.
  EXPECT_EQ(j.find("fall_reason"), std::string::npos);
  EXPECT_EQ(j.find("diverged_reason"), std::string::npos);
  r.fell = true;
  r.fall_reason = "base tilt 31 deg";
  r.fall_time = 2.5;
  r.diverged = true;
  r.diverged_reason = "qacc";
  r.diverged_time = 2.75;
  j = sim::humanoid_summary_json(r);
  EXPECT_NE(j.find("\"fall_reason\": \"base tilt 31 deg\", \"fall_time\": 2.5"), std::string::npos)
      << j;
  EXPECT_NE(j.find("\"diverged_reason\": \"qacc\", \"diverged_time\": 2.75"), std::string::npos)
      << j;
  EXPECT_NE(j.find("\"outcome\": \"diverged\""), std::string::npos) << j;
}

TEST(HumanoidReport, JointLimitsListEveryJointWithItsStretches) {
  sim::HumanoidRunResult r = performed();
  EXPECT_NE(sim::humanoid_summary_json(r).find("\"joint_limits\": []"), std::string::npos);
  sim::JointLimitHits knee;
  knee.joint = "r_leg_kny";
  knee.torque.cycles = 210;
  knee.torque.first_time = 2.518;
  knee.torque.longest = 0.42;
  knee.peak_torque_ratio = 1.0;
  sim::JointLimitHits elbow;
  elbow.joint = "l_arm_elx \"quoted\"";
  elbow.range.cycles = 3;
  elbow.range.first_time = 0.25;
  elbow.range.longest = 0.004;
  elbow.range_bound = 1;
  elbow.peak_torque_ratio = kNaN;
  r.joint_limits = {knee, elbow};
  const std::string j = sim::humanoid_summary_json(r);
  EXPECT_EQ(json_error(j), "") << j;
  EXPECT_NE(j.find("\"joint_limits\": [{\"joint\": \"r_leg_kny\", \"torque\": {\"cycles\": 210, "
                   "\"first_time\": 2.518, \"longest\": 0.42}, \"range\": {\"cycles\": 0, "
                   "\"first_time\": null, \"longest\": 0}, \"range_bound\": null, "
                   "\"peak_torque_ratio\": 1}, "
                   "{\"joint\": \"l_arm_elx \\\"quoted\\\"\", \"torque\": {\"cycles\": 0, "
                   "\"first_time\": null, \"longest\": 0}, \"range\": {\"cycles\": 3, "
                   "\"first_time\": 0.25, \"longest\": 0.004}, \"range_bound\": \"upper\", "
                   "\"peak_torque_ratio\": null}]}"),
            std::string::npos)
      << j;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ','))
    out.push_back(cell);
  return out;
}

TEST(HumanoidReport, CsvHasOneColumnPerHeaderAndTheLoggedValues) {
  sim::HumanoidRunResult r = performed();
  for (int k = 0; k < 3; ++k) {
    sim::HumanoidSample s;
    s.t = 0.002 * k;
    s.com_true = Vector3d(0.1 * k, -0.2, 0.9);
    s.tilt_deg = 0.5 * k;
    s.contact_mask = 3;
    s.limb_measured[1] = Vector6d::Constant(100.0 + k);
    s.limb_force_true[3] = Vector3d(1.0, 2.0, 3.0 + k);
    s.times.total = 12.5 + k;
    r.log.push_back(s);
  }
  const std::string path = ::testing::TempDir() + "/mcpc_report_test.csv";
  sim::write_humanoid_csv(r, path);
  std::ifstream f(path);
  std::string line;
  ASSERT_TRUE(std::getline(f, line));
  const std::vector<std::string> header = split(line);
  // t, 9 vectors of 3, tilt, mask, status, 4 limbs x 2 wrenches x 6, 4 limbs x 4 vectors x 3, 5
  // stage times.
  EXPECT_EQ(header.size(), 1u + 27u + 3u + 48u + 48u + 5u);
  const auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return header.size();
  };
  int rows = 0;
  while (std::getline(f, line)) {
    const std::vector<std::string> v = split(line);
    ASSERT_EQ(v.size(), header.size()) << line;
    EXPECT_DOUBLE_EQ(std::stod(v[column("t")]), 0.002 * rows);
    EXPECT_DOUBLE_EQ(std::stod(v[column("com_true_x")]), 0.1 * rows);
    EXPECT_DOUBLE_EQ(std::stod(v[column("tilt_deg")]), 0.5 * rows);
    EXPECT_EQ(v[column("contact_mask")], "3");
    EXPECT_DOUBLE_EQ(std::stod(v[column("right_foot_measured_nz")]), 100.0 + rows);
    EXPECT_DOUBLE_EQ(std::stod(v[column("right_hand_force_true_z")]), 3.0 + rows);
    EXPECT_DOUBLE_EQ(std::stod(v[column("us_total")]), 12.5 + rows);
    ++rows;
  }
  EXPECT_EQ(rows, 3);
  std::remove(path.c_str());
  EXPECT_THROW(sim::write_humanoid_csv(r, "/nonexistent-dir/x.csv"), std::runtime_error);
}

}  // namespace
}  // namespace mcpc

namespace mcpc {
namespace {

// What a bad option throws: std::invalid_argument whose message starts with the field.
std::string rejection(const sim::HumanoidSimOptions& o) {
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// The README's rates of a full-body run (mcpc-sim): physics at 1 kHz, the controller at 500 Hz
// (the paper's 2 ms, Sec. V-A) for every shipped motion, whatever its controller settings.
TEST(HumanoidOptions, PhysicsAt1kHzAndTheControllerAt500Hz) {
  EXPECT_EQ(sim::HumanoidSimOptions{}.physics_dt, 0.001);
  for (const char* name : {"walk_flat", "walk_stairs", "walk_ramp", "scaffold_wall",
                           "handrail_stairs", "ladder", "hands_support_swing", "moving_floors"}) {
    const motion::Motion m = motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                                      "/examples/motions/" + name + ".yaml");
    EXPECT_EQ(sim::humanoid_controller_params(m).controller.planner.control_dt, 0.002) << name;
  }
}

TEST(HumanoidOptions, EveryBoundNamesItsField) {
  EXPECT_EQ(rejection(sim::HumanoidSimOptions{}), "");
  using O = sim::HumanoidSimOptions;
  struct Case {
    const char* field;
    void (*set)(O&);
  };
  const Case cases[] = {
      {"physics_dt", [](O& o) { o.physics_dt = 0.0; }},
      {"physics_dt", [](O& o) { o.physics_dt = 0.0101; }},
      {"physics_dt", [](O& o) { o.physics_dt = kNaN; }},
      {"duration", [](O& o) { o.duration = 0.0; }},
      {"duration", [](O& o) { o.duration = O::kMaxDuration * 1.0001; }},
      {"duration", [](O& o) { o.duration = kInf; }},
      {"duration", [](O& o) { o.duration = kNaN; }},
      {"push_time", [](O& o) { o.push_time = kNaN; }},
      {"push[0]", [](O& o) { o.push = Vector3d(kNaN, 0.0, 0.0); }},
      {"push", [](O& o) { o.push = Vector3d(0.0, 8.0, 6.01); }},  // |push| 10.008 m/s
      {"mass_error", [](O& o) { o.mass_error = -0.9; }},
      {"mass_error", [](O& o) { o.mass_error = 10.0; }},
      {"settle_time", [](O& o) { o.settle_time = -0.001; }},
      {"settle_time", [](O& o) { o.settle_time = 10.001; }},
      {"fall_tilt_deg", [](O& o) { o.fall_tilt_deg = 0.0; }},
      {"fall_tilt_deg", [](O& o) { o.fall_tilt_deg = 90.001; }},
      {"grasp_capture_distance", [](O& o) { o.grasp_capture_distance = 0.0; }},
      {"grasp_force_limit", [](O& o) { o.grasp_force_limit = -1.0; }},
      {"filmstrip_frames", [](O& o) { o.filmstrip_frames = 0; }},
      {"filmstrip_frames", [](O& o) { o.filmstrip_frames = 101; }},
      {"video_fps", [](O& o) { o.video_fps = 241; }},
      {"max_log_samples", [](O& o) { o.max_log_samples = 0; }},
      {"mpc_rate", [](O& o) { o.mpc_rate = -1.0; }},
      {"mpc_rate", [](O& o) { o.mpc_rate = kNaN; }},
      {"mpc_steps", [](O& o) { o.mpc_steps = 0; }},
      {"mpc_steps", [](O& o) { o.mpc_steps = 251; }},
      {"mpc_horizon", [](O& o) { o.mpc_horizon = 0.0; }},
      {"fault.time",
       [](O& o) {
         o.fault.kind = sim::SensorFault::Kind::kImuNan;
         o.fault.duration = 1.0;
         o.fault.time = -0.1;
       }},
      {"fault.duration",
       [](O& o) {
         o.fault.kind = sim::SensorFault::Kind::kDroppedCycles;
         o.fault.duration = 0.0;
       }},
      {"fault.magnitude",
       [](O& o) {
         o.fault.kind = sim::SensorFault::Kind::kFtSpike;
         o.fault.duration = 1.0;
         o.fault.magnitude = kInf;
       }},
      {"fault.index",
       [](O& o) {
         o.fault.kind = sim::SensorFault::Kind::kFrozenEncoder;
         o.fault.duration = 1.0;
         o.fault.index = -1;
       }},
  };
  for (const Case& c : cases) {
    O o;
    c.set(o);
    const std::string m = rejection(o);
    EXPECT_EQ(m.rfind("HumanoidSimOptions." + std::string(c.field) + " = ", 0), 0u)
        << c.field << ": " << m;
    EXPECT_NE(m.find(": must be "), std::string::npos) << m;
  }
  // The bounds themselves pass.
  O o;
  o.physics_dt = 0.01;
  o.duration = O::kMaxDuration;
  o.push = Vector3d(0.0, 6.0, 8.0);
  o.fall_tilt_deg = 90.0;
  o.settle_time = 10.0;
  o.filmstrip_frames = 100;
  EXPECT_EQ(rejection(o), "");
  o.duration = -1.0;  // the motion's end + 1.5 s
  EXPECT_EQ(rejection(o), "");
}

TEST(HumanoidOptions, PushesAndFaultsMustHappenInTheRun) {
  const motion::Motion m = motion::load_motion_string(test::kStandMotion, "stand");
  const std::array<bool, kNumStandardLimbs> ft = {true, true, false, true};
  const auto reason = [&](const sim::HumanoidSimOptions& o) {
    try {
      o.validate_for(m, 30, ft);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  sim::HumanoidSimOptions o;
  EXPECT_EQ(reason(o), "");
  EXPECT_DOUBLE_EQ(o.end_time(m), 4.5);  // the motion's end + 1.5 s
  o.push_time = 4.5;                     // the run is [0, 4.5)
  EXPECT_EQ(reason(o).rfind("HumanoidSimOptions.push_time = 4.5", 0), 0u) << reason(o);
  o.push_time = 4.49;
  EXPECT_EQ(reason(o), "");
  o.duration = 2.0;
  EXPECT_NE(reason(o), "");  // now after the end
  o = sim::HumanoidSimOptions{};
  o.fault.kind = sim::SensorFault::Kind::kFtSpike;
  o.fault.duration = 0.5;
  o.fault.time = 4.5;
  EXPECT_EQ(reason(o).rfind("HumanoidSimOptions.fault.time = 4.5", 0), 0u) << reason(o);
  o.fault.time = 1.0;
  o.fault.index = 2;  // the left hand has no F/T sensor here
  EXPECT_EQ(reason(o).rfind("HumanoidSimOptions.fault.index = 2", 0), 0u) << reason(o);
  o.fault.index = 4;
  EXPECT_NE(reason(o), "");
  o.fault.index = 3;
  EXPECT_EQ(reason(o), "");
  o.fault.kind = sim::SensorFault::Kind::kEncoderBias;
  o.fault.index = 30;
  EXPECT_EQ(reason(o).rfind("HumanoidSimOptions.fault.index = 30", 0), 0u) << reason(o);
  o.fault.index = 29;
  EXPECT_EQ(reason(o), "");
}

}  // namespace
}  // namespace mcpc
