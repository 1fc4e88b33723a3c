// The report of a full-body run: its outcome, the log as CSV and the summary as JSON.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "mcpc/mujoco/humanoid_simulation.hpp"

namespace mcpc::sim {

namespace {

// A JSON string literal: quotes, backslashes and control characters escaped, bytes that are not
// UTF-8 replaced by U+FFFD, so any name a motion file holds prints as valid JSON.
std::string json_string(const std::string& s) {
  std::string o = "\"";
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += static_cast<char>(c);
      ++i;
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      o += buf;
      ++i;
    } else if (c < 0x80) {
      o += static_cast<char>(c);
      ++i;
    } else {
      // A well-formed UTF-8 sequence (no overlongs, no surrogates, <= U+10FFFF) passes as is.
      const int len = c >= 0xf0 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 ? 2 : 0;
      bool ok = len > 0 && c <= 0xf4 && i + static_cast<std::size_t>(len) <= n;
      for (int k = 1; ok && k < len; ++k) {
        ok = (static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]) & 0xc0) == 0x80;
      }
      if (ok && len >= 3) {
        const unsigned char c1 = static_cast<unsigned char>(s[i + 1]);
        if (c == 0xe0 && c1 < 0xa0) ok = false;   // overlong
        if (c == 0xed && c1 >= 0xa0) ok = false;  // surrogate
        if (c == 0xf0 && c1 < 0x90) ok = false;   // overlong
        if (c == 0xf4 && c1 >= 0x90) ok = false;  // beyond U+10FFFF
      }
      if (ok) {
        o.append(s, i, static_cast<std::size_t>(len));
        i += static_cast<std::size_t>(len);
      } else {
        o += "\\ufffd";
        ++i;
      }
    }
  }
  return o + "\"";
}

// A JSON number; null for NaN and infinities (JSON has no literal for them).
std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

bool all_finite(const HumanoidRunResult& r) {
  double sum = r.max_tilt_deg + r.final_com_error + r.max_com_error + r.max_estimate_error +
               r.update_p50 + r.update_p99 + r.update_max;
  for (double w : r.wrench_rms)
    sum += w;
  return std::isfinite(sum);
}

}  // namespace

const char* to_string(HumanoidOutcome outcome) noexcept {
  switch (outcome) {
    case HumanoidOutcome::kPerformed:
      return "performed";
    case HumanoidOutcome::kFell:
      return "fell";
    case HumanoidOutcome::kNotPerformed:
      return "not_performed";
    case HumanoidOutcome::kDiverged:
      return "diverged";
  }
  return "invalid";
}

HumanoidOutcome humanoid_outcome(const HumanoidRunResult& r, double com_tolerance) noexcept {
  if (r.diverged) return HumanoidOutcome::kDiverged;
  if (r.fell) return HumanoidOutcome::kFell;
  if (!r.reached_end || !all_finite(r) || !(r.final_com_error <= com_tolerance)) {
    return HumanoidOutcome::kNotPerformed;
  }
  return HumanoidOutcome::kPerformed;
}

void write_humanoid_csv(const HumanoidRunResult& r, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << "t";
  for (const char* v : {"com_ref", "com_planned", "com_desired", "com_estimated", "com_true",
                        "euler_true", "zmp_planned", "zmp_desired", "zmp_measured"}) {
    for (const char* a : {"x", "y", "z"})
      f << "," << v << "_" << a;
  }
  f << ",tilt_deg,contact_mask,status";
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    for (const char* kind : {"desired", "measured"}) {
      for (const char* a : {"fx", "fy", "fz", "nx", "ny", "nz"}) {
        f << "," << limb_name(l) << "_" << kind << "_" << a;
      }
    }
  }
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    for (const char* kind : {"target", "true", "compliance", "force_true"}) {
      for (const char* a : {"x", "y", "z"})
        f << "," << limb_name(l) << "_" << kind << "_" << a;
    }
  }
  f << ",us_validation,us_estimation,us_controller,us_ik,us_total\n";
  f.precision(9);
  for (const HumanoidSample& s : r.log) {
    f << s.t;
    for (const Vector3d* v :
         {&s.com_ref, &s.com_planned, &s.com_desired, &s.com_estimated, &s.com_true, &s.euler_true,
          &s.zmp_planned, &s.zmp_desired, &s.zmp_measured}) {
      f << "," << v->x() << "," << v->y() << "," << v->z();
    }
    f << "," << s.tilt_deg << "," << s.contact_mask << "," << static_cast<int>(s.status);
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      for (const Vector6d* w : {&s.limb_desired[static_cast<std::size_t>(l)],
                                &s.limb_measured[static_cast<std::size_t>(l)]}) {
        for (int i = 0; i < 6; ++i)
          f << "," << (*w)(i);
      }
    }
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      for (const Vector3d* v :
           {&s.limb_target[static_cast<std::size_t>(l)], &s.limb_true[static_cast<std::size_t>(l)],
            &s.limb_compliance[static_cast<std::size_t>(l)],
            &s.limb_force_true[static_cast<std::size_t>(l)]}) {
        f << "," << v->x() << "," << v->y() << "," << v->z();
      }
    }
    f << "," << s.times.validation << "," << s.times.estimation << "," << s.times.controller << ","
      << s.times.ik << "," << s.times.total << "\n";
  }
  if (!f) throw std::runtime_error("error writing " + path);
}

std::string humanoid_summary_json(const HumanoidRunResult& r, double com_tolerance) {
  std::ostringstream os;
  const auto num = [](double v) { return json_number(v); };
  const auto per_limb = [&](const std::array<double, kNumStandardLimbs>& v) {
    std::string o = "{";
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      o += (l ? ", " : "") + json_string(limb_name(l)) + ": " +
           json_number(v[static_cast<std::size_t>(l)]);
    }
    return o + "}";
  };
  os << "{\"motion\": " << json_string(r.name)
     << ", \"outcome\": " << json_string(to_string(humanoid_outcome(r, com_tolerance)))
     << ", \"fell\": " << (r.fell ? "true" : "false");
  if (r.fell) {
    os << ", \"fall_reason\": " << json_string(r.fall_reason)
       << ", \"fall_time\": " << num(r.fall_time);
  }
  os << ", \"diverged\": " << (r.diverged ? "true" : "false");
  if (r.diverged) {
    os << ", \"diverged_reason\": " << json_string(r.diverged_reason)
       << ", \"diverged_time\": " << num(r.diverged_time);
  }
  os << ", \"max_tilt_deg\": " << num(r.max_tilt_deg)
     << ", \"final_com_error\": " << num(r.final_com_error)
     << ", \"max_com_error\": " << num(r.max_com_error)
     << ", \"max_estimate_error\": " << num(r.max_estimate_error)
     << ", \"wrench_rms\": " << per_limb(r.wrench_rms)
     << ", \"realtime_factor\": " << num(r.realtime_factor)
     << ", \"update_us\": {\"p50\": " << num(r.update_p50) << ", \"p99\": " << num(r.update_p99)
     << ", \"max\": " << num(r.update_max) << "}, \"sim_time\": " << num(r.sim_time)
     << ", \"not_ok_cycles\": " << r.not_ok << ", \"holding_cycles\": " << r.holding
     << ", \"peak_normal_force\": " << per_limb(r.peak_normal_force);
  os << ", \"fault\": {\"degraded_cycles\": " << r.fault_degraded
     << ", \"holding_cycles\": " << r.fault_holding
     << ", \"first_message\": " << json_string(r.fault_message) << "}";
  os << ", \"grasps\": {\"engaged\": " << r.grasps << ", \"slipped\": " << r.grasp_slips
     << ", \"missed\": " << r.grasp_misses
     << ", \"max_release_force\": " << num(r.max_grasp_release_force)
     << ", \"max_engage_distance\": " << num(r.max_grasp_engage_distance) << ", \"reversed\": [";
  for (int l = 0, n = 0; l < kNumStandardLimbs; ++l) {
    if (r.grasps_reversed[static_cast<std::size_t>(l)])
      os << (n++ ? ", " : "") << json_string(limb_name(l));
  }
  os << "]}";
  os << ", \"angular_momentum\": {\"base_vs_model\": " << num(r.momentum_base_error)
     << ", \"all_vs_model\": " << num(r.momentum_all_error)
     << ", \"all_vs_model_commanded\": " << num(r.momentum_commanded_error)
     << ", \"model_vs_euler_rate\": " << num(r.momentum_euler_error) << "}";
  os << ", \"projection_error\": {\"planned_force\": " << num(r.planned_projection_force)
     << ", \"planned_moment\": " << num(r.planned_projection_moment)
     << ", \"desired_force\": " << num(r.desired_projection_force)
     << ", \"desired_moment\": " << num(r.desired_projection_moment) << "}";
  os << ", \"mpc\": {\"updates\": " << r.mpc_updates << ", \"failures\": " << r.mpc_failures
     << ", \"update_p50_us\": " << num(r.mpc_update_p50)
     << ", \"update_max_us\": " << num(r.mpc_update_max) << ", \"total_s\": " << num(r.mpc_total)
     << ", \"max_kkt_error\": " << num(r.mpc_max_kkt_error) << "}";
  os << ", \"planner\": " << json_string(to_string(r.planner));
  os << ", \"centroidal\": {\"feedback_force\": " << num(r.mean_feedback_force)
     << ", \"feedback_moment\": " << num(r.mean_feedback_moment)
     << ", \"com_acceleration\": " << num(r.mean_com_acceleration)
     << ", \"angular_momentum\": " << num(r.mean_angular_momentum)
     << ", \"planner_us\": {\"p50\": " << num(r.planner_p50) << ", \"max\": " << num(r.planner_max)
     << ", \"total_s\": " << num(r.planner_total) << "}, \"control_p50_us\": " << num(r.control_p50)
     << "}";
  // Where the robot met its limits (docs/robots.md, "When a motion fails").
  auto stretch = [&](const LimitStretch& x) {
    return "{\"cycles\": " + std::to_string(x.cycles) +
           ", \"first_time\": " + (x.cycles > 0 ? num(x.first_time) : std::string("null")) +
           ", \"longest\": " + num(x.longest) + "}";
  };
  os << ", \"joint_limits\": [";
  for (std::size_t i = 0; i < r.joint_limits.size(); ++i) {
    const JointLimitHits& h = r.joint_limits[i];
    os << (i ? ", " : "") << "{\"joint\": " << json_string(h.joint)
       << ", \"torque\": " << stretch(h.torque) << ", \"range\": " << stretch(h.range)
       << ", \"range_bound\": "
       << (h.range_bound < 0   ? "\"lower\""
           : h.range_bound > 0 ? "\"upper\""
                               : "null")
       << ", \"peak_torque_ratio\": " << num(h.peak_torque_ratio) << "}";
  }
  os << "]}";
  return os.str();
}

}  // namespace mcpc::sim
