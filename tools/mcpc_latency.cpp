// mcpc-latency: the real-time latency of Controller::update() per stage, as JSON.
//
//   mcpc-latency [--scene A|B|C]... [--motion FILE]... [--whole-body FILE]... [--cycles N]
//                [--repeat R] [--dt S] [--mlockall] [--cpu K] [--fifo PRIO] [--max-ratio X]
//                [--max-us U] [--trace P]
//
// Each run drives one Controller through a deterministic sequence of cycles: a paper contact
// set (A: scaffold + wall, B: stairs + handrails, C: ladder; tests/contact/paper_contact_sets.hpp)
// with a CoM reference that steps 2 cm every 0.8 s, or a motion file (contact switches, swing
// limbs, the motion's reference rules) under the paper's options for it
// (sim::paper_scenario_options). The robot is a perfect follower: the "actual" state is the
// previous r^d and each limb's F/T reading is its previous desired wrench, so every cycle's input
// is a function of the previous output alone and a replay from reset() repeats it bit for bit.
//
// --whole-body FILE times WholeBodyController::update() instead, the whole Fig. 1 loop from the
// sensors to the joint commands, on the humanoid in MuJoCo running the motion file (the closed
// loop of mcpc-sim, with the paper's presets; built only with MuJoCo). A replay rebuilds the
// simulation and resets the controller (not timed); MuJoCo is deterministic, so the readings,
// and so the cycles, repeat too. Its stages are the controller's own (validation, estimation,
// controller, ik, total) and the centroidal pipeline's inside "controller".
//
// --repeat R replays the sequence R times (reset() before each) and takes, per cycle and stage,
// the minimum over the replays: the operating system's interruptions (preemption, interrupts,
// page faults) rarely hit the same cycle twice, so what remains is the algorithm's own cost,
// including its first cycle after reset() and every contact switch.
//
// Output (stdout): {"tool", "realtime": {what was asked and what the system granted},
// "runs": [{"name", "cycles", "repeat", "deterministic", "not_ok", "stages": {stage: {"p50",
// "p99", "p999", "max", "max_cycle"}}, "worst_over_median"}]}, times in microseconds; "update"
// is measured around the call, the other stages are ControllerOutput::times (and
// WholeBodyOutput::times for --whole-body).
// Exit codes: 0 ok, 1 a run failed (unreadable motion, reset refused), 2 bad arguments,
// 3 a bound given by --max-ratio (worst "update" cycle / its median) or --max-us was exceeded.
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "contact/paper_contact_sets.hpp"
#include "mcpc/config/version.hpp"
#include "mcpc/control/controller.hpp"
#include "mcpc/control/motion_input.hpp"
#include "mcpc/math/stats.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/sim/scenario_simulation.hpp"
#ifdef MCPC_LATENCY_MUJOCO
#include "mcpc/mujoco/humanoid_simulation.hpp"
#endif

namespace {

using namespace mcpc;
using Clock = std::chrono::steady_clock;

const char* kUsage =
    "usage: mcpc-latency [--scene A|B|C]... [--motion FILE]... [options]\n"
    "  --scene S      a paper contact set, A (scaffold + wall), B (stairs + handrails) or\n"
    "                 C (ladder); CoM reference stepping 2 cm every 0.8 s (default: A, B, C)\n"
    "  --motion FILE  a motion file (examples/motions/*.yaml) with its paper options\n"
    "  --whole-body FILE  WholeBodyController::update() on the humanoid in MuJoCo running the\n"
    "                 motion file (sensors to joint commands; needs a build with MuJoCo)\n"
    "  --cycles N     cycles per run, 1 to 1e7 (default: 5000 for a scene, the motion + 1 s for\n"
    "                 a motion)\n"
    "  --repeat R     replay each run R times from reset(); per cycle the minimum (default 1)\n"
    "  --dt S         control period [s], 1e-4 to 0.005 (default 0.002, Sec. V-A)\n"
    "  --mlockall     lock all memory (mlockall MCL_CURRENT | MCL_FUTURE)\n"
    "  --cpu K        pin the process to CPU K\n"
    "  --fifo PRIO    run SCHED_FIFO at priority PRIO (1-99)\n"
    "  --max-ratio X  exit 3 if a run's worst update() exceeds X times its median\n"
    "  --max-us U     exit 3 if a run's worst update() exceeds U microseconds\n"
    "  --trace PREFIX write PREFIX_<run>.csv: per cycle the (minimum) stage times, the number of\n"
    "                 contacts, the solvers' iterations and the IK's linear solves\n"
    "Prints JSON: p50 / p99 / p99.9 / max per stage [us]; a refused real-time request is\n"
    "reported on stderr and under \"realtime\" and the run goes on without it.\n";

int usage_error(const std::string& why) {
  std::fprintf(stderr, "mcpc-latency: %s\n%s", why.c_str(), kUsage);
  return 2;
}

bool parse_double(const char* text, double& out) {
  errno = 0;
  char* end = nullptr;
  out = std::strtod(text, &end);
  return errno == 0 && end != text && *end == '\0' && std::isfinite(out);
}

bool parse_int(const char* text, long lo, long hi, long& out) {
  errno = 0;
  char* end = nullptr;
  out = std::strtol(text, &end, 10);
  return errno == 0 && end != text && *end == '\0' && out >= lo && out <= hi;
}

// The stages of a Controller run, in this order: "update" timed here, the others by the
// controller.
const std::vector<const char*> kControllerStages = {
    "update", "reference", "preview", "projection", "feedback", "distribution", "damping", "total"};
// A WholeBodyController run: "update" (WholeBodyOutput::times.total), its other stages, then the
// centroidal pipeline's ControllerOutput::times (part of "controller").
const std::vector<const char*> kWholeBodyStages = {
    "update",  "validation", "estimation", "controller",   "ik",     "reference",
    "preview", "projection", "feedback",   "distribution", "damping"};

// Per cycle, besides the stage times: what the cycle did (for --trace).
constexpr int kExtra = 5;  // contacts, projection, distribution and IK iterations, IK solves
const char* const kExtraNames =
    "contacts,projection_iterations,distribution_iterations,"
    "ik_iterations,ik_solves";

// The controller's stage times into row[first...], its counts into extra[0..2].
void record_controller(const ControllerOutput& o, double* row, double* extra) {
  row[0] = o.times.reference;
  row[1] = o.times.preview;
  row[2] = o.times.projection;
  row[3] = o.times.feedback;
  row[4] = o.times.distribution;
  row[5] = o.times.damping;
  extra[0] = o.num_contacts;
  extra[1] = o.projection_iterations;
  extra[2] = o.distribution_iterations;
  extra[3] = 0.0;
  extra[4] = 0.0;
}

// row = [update, the controller's six stages, total], then the kExtra counts.
void record(const ControllerOutput& o, double update_us, double* row) {
  row[0] = update_us;
  record_controller(o, row + 1, row + 8);
  row[7] = o.times.total;
}

// One deterministic sequence of controller inputs; reset() starts it over.
class Workload {
 public:
  virtual ~Workload() = default;
  virtual const std::string& name() const = 0;
  virtual int default_cycles() const = 0;
  /// The stages a cycle reports (row[0 .. size), then kExtra counts).
  virtual const std::vector<const char*>& stages() const { return kControllerStages; }
  /// Starts over; false if the controller refused the initial state.
  virtual bool reset() = 0;
  /// Prepares cycle k's input (not timed), runs update() (timed into row), returns whether its
  /// status was ok.
  virtual bool cycle(int k, double* row) = 0;
  /// A digest of the last output (to check that replays are identical).
  virtual double digest() const = 0;
};

double output_digest(const ControllerOutput& o) {
  return o.desired.com.sum() + o.desired.euler.sum() + o.desired_wrench.sum() +
         o.distributed_wrench.sum() + o.limbs[0].compliance_position.sum();
}

class StepReference final : public CentroidalReferenceSource {
 public:
  explicit StepReference(const Vector3d& com) : com_(com) {}
  CentroidalReference reference(double t) const noexcept override {
    CentroidalReference r;
    r.com = com_ + Vector3d(0.02 * static_cast<double>(static_cast<long>(t / 0.8) % 2), 0.0, 0.0);
    return r;
  }

 private:
  Vector3d com_;
};

class SceneWorkload final : public Workload {
 public:
  SceneWorkload(char which, double dt)
      : scene_(which == 'A'   ? contact::scenes::scene_a()
               : which == 'B' ? contact::scenes::scene_b()
                              : contact::scenes::scene_c()),
        name_(std::string(1, which)),
        controller_(params(dt)),
        ref_(scene_.com) {
    in_.contacts = &scene_.contacts;
    for (int i = 0; i < scene_.contacts.size(); ++i) {
      const contact::Contact& c = scene_.contacts[i];
      ControllerLimbInput& li = in_.limbs[static_cast<std::size_t>(c.limb())];
      li.desired_position = c.position();
      li.desired_rotation = c.rotation();
    }
  }
  const std::string& name() const override { return name_; }
  int default_cycles() const override { return 5000; }
  bool reset() override {
    const CentroidalState init = CentroidalState::from_euler(scene_.com, Vector3d::Zero(),
                                                             Vector3d::Zero(), Vector3d::Zero());
    for (ControllerLimbInput& li : in_.limbs)
      li.measured_wrench.setZero();
    // The horizon and both solvers' warm starts prepared outside the loop, as an integrator does.
    return controller_.reset(init, ref_) && controller_.warm_start(scene_.contacts);
  }
  bool cycle(int, double* row) override {
    const ControllerOutput& prev = controller_.output();
    in_.actual = prev.desired;
    for (int l = 0; l < kMaxLimbs; ++l) {
      in_.limbs[static_cast<std::size_t>(l)].measured_wrench =
          prev.limbs[static_cast<std::size_t>(l)].desired_wrench_local;
    }
    const Clock::time_point a = Clock::now();
    const ControllerOutput& o = controller_.update(in_, ref_);
    const Clock::time_point b = Clock::now();
    record(o, std::chrono::duration<double, std::micro>(b - a).count(), row);
    return o.status == ControllerStatus::kOk;
  }
  double digest() const override { return output_digest(controller_.output()); }

 private:
  static ControllerParams params(double dt) {
    ControllerParams p;
    p.planner.control_dt = dt;
    return p;
  }
  contact::scenes::PaperScene scene_;
  std::string name_;
  Controller controller_;
  StepReference ref_;
  ControllerInput in_;
};

class MotionWorkload final : public Workload {
 public:
  MotionWorkload(const std::string& path, double dt)
      : motion_(motion::load_motion_file(path)),
        input_(motion_),
        controller_(params(motion_, dt)),
        dt_(dt) {
    name_ = motion_.name;
  }
  const std::string& name() const override { return name_; }
  int default_cycles() const override {
    return static_cast<int>(std::ceil((input_.end_time() + 1.0 - input_.start_time()) / dt_));
  }
  bool reset() override {
    const double t0 = input_.start_time();
    const CentroidalReference r0 = input_.timeline().sample(t0);
    const CentroidalState init =
        CentroidalState::from_euler(r0.com, Vector3d::Zero(), r0.euler, Vector3d::Zero());
    in_ = ControllerInput{};
    in_.contacts = &input_.contacts();
    input_.update(t0);  // C^d at t0 (update() is a function of t: cycle 0 sees the same)
    return controller_.reset(init, input_.references(), t0) &&
           controller_.warm_start(input_.contacts());
  }
  bool cycle(int k, double* row) override {
    const double t = input_.start_time() + static_cast<double>(k) * dt_;
    const WholeBodyInput& wi = input_.update(t);
    const ControllerOutput& prev = controller_.output();
    in_.actual = prev.desired;
    for (int l = 0; l < kMaxLimbs; ++l) {
      const std::size_t li = static_cast<std::size_t>(l);
      if (wi.limbs[li].active) {  // a limb without a target keeps its last pose
        in_.limbs[li].desired_position = wi.limbs[li].position;
        in_.limbs[li].desired_rotation = wi.limbs[li].rotation;
      }
      in_.limbs[li].measured_wrench = prev.limbs[li].desired_wrench_local;
    }
    const Clock::time_point a = Clock::now();
    const ControllerOutput& o = controller_.update(in_, input_.references());
    const Clock::time_point b = Clock::now();
    record(o, std::chrono::duration<double, std::micro>(b - a).count(), row);
    return o.status == ControllerStatus::kOk;
  }
  double digest() const override { return output_digest(controller_.output()); }

 private:
  static ControllerParams params(const motion::Motion& motion, double dt) {
    ControllerParams p = sim::paper_scenario_options(motion).controller;
    p.planner.control_dt = dt;
    return p;
  }
  motion::Motion motion_;
  sim::MotionInput input_;
  Controller controller_;
  ControllerInput in_;
  double dt_;
  std::string name_;
};

#ifdef MCPC_LATENCY_MUJOCO
// The humanoid in MuJoCo under WholeBodyController (sim::HumanoidLoop, as mcpc-sim runs it).
class WholeBodyWorkload final : public Workload {
 public:
  WholeBodyWorkload(const std::string& path, double dt) : motion_(motion::load_motion_file(path)) {
    name_ = "whole_body:" + motion_.name;
    options_.controller = sim::humanoid_controller_params(motion_);
    options_.controller.controller.planner.control_dt = dt;
    dt_ = dt;
    loop_ = std::make_unique<sim::HumanoidLoop>(motion_, options_);  // throws like mcpc-sim
    end_ = motion_.sequence.end_time();
  }
  const std::string& name() const override { return name_; }
  int default_cycles() const override {
    return static_cast<int>(std::ceil((end_ + 1.0 - loop_->start_time()) / dt_));
  }
  const std::vector<const char*>& stages() const override { return kWholeBodyStages; }
  bool reset() override {
    loop_.reset();
    loop_ = std::make_unique<sim::HumanoidLoop>(motion_, options_);
    return loop_->controller().output().status != WholeBodyStatus::kNotInitialized;
  }
  bool cycle(int, double* row) override {
    // step() also reads the sensors, writes the commands and advances the physics, so "update"
    // is the controller's own total (WholeBodyOutput::times.total), not the time around step().
    const WholeBodyOutput& o = loop_->step();
    row[0] = o.times.total;
    row[1] = o.times.validation;
    row[2] = o.times.estimation;
    row[3] = o.times.controller;
    row[4] = o.times.ik;
    const ControllerOutput& c = loop_->controller().controller_output();
    record_controller(c, row + 5, row + 11);
    row[11 + 3] = o.ik.iterations;
    row[11 + 4] = o.ik.solves;
    return o.status == WholeBodyStatus::kOk;
  }
  double digest() const override {
    const WholeBodyOutput& o = loop_->controller().output();
    double d = output_digest(loop_->controller().controller_output());
    for (const double v : o.command.positions)
      d += v;
    return d;
  }

 private:
  motion::Motion motion_;
  sim::HumanoidSimOptions options_;
  std::unique_ptr<sim::HumanoidLoop> loop_;
  std::string name_;
  double dt_ = 0.002;
  double end_ = 0.0;
};
#endif

struct RealtimeRequest {
  bool mlock = false;
  long cpu = -1;
  long fifo = 0;
};

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// Applies what was asked; returns the "realtime" JSON object and warns on stderr per refusal.
std::string apply_realtime(const RealtimeRequest& rq) {
  std::string js = "{";
  auto item = [&js](const char* key, bool asked, bool ok, const std::string& detail) {
    if (js.size() > 1) js += ", ";
    js += std::string("\"") + key + "\": {\"requested\": " + (asked ? "true" : "false");
    if (asked) {
      js += std::string(", \"granted\": ") + (ok ? "true" : "false");
      if (!ok) {
        js += ", \"error\": " + json_string(detail);
        std::fprintf(stderr, "mcpc-latency: %s refused: %s (continuing without it)\n", key,
                     detail.c_str());
      }
    }
    js += "}";
  };
  if (rq.mlock) {
    const bool ok = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    item("mlockall", true, ok, ok ? "" : std::strerror(errno));
  } else {
    item("mlockall", false, false, "");
  }
  if (rq.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<int>(rq.cpu), &set);
    const bool ok = sched_setaffinity(0, sizeof(set), &set) == 0;
    item("cpu", true, ok, ok ? "" : std::strerror(errno));
  } else {
    item("cpu", false, false, "");
  }
  if (rq.fifo > 0) {
    sched_param sp{};
    sp.sched_priority = static_cast<int>(rq.fifo);
    const bool ok = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
    item("sched_fifo", true, ok, ok ? "" : std::strerror(errno));
  } else {
    item("sched_fifo", false, false, "");
  }
  return js + "}";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char> scenes;
  std::vector<std::string> motions, whole_body;
  long cycles = 0, repeat = 1;
  double dt = 0.002, max_ratio = 0.0, max_us = 0.0;
  std::string trace;
  RealtimeRequest rq;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--mlockall") {
      rq.mlock = true;
      continue;
    }
    const bool takes_value = a == "--scene" || a == "--motion" || a == "--whole-body" ||
                             a == "--cycles" || a == "--repeat" || a == "--dt" || a == "--cpu" ||
                             a == "--fifo" || a == "--max-ratio" || a == "--max-us" ||
                             a == "--trace";
    if (!takes_value) return usage_error("unknown argument '" + a + "'");
    if (i + 1 >= argc) return usage_error(a + " needs a value");
    const char* v = argv[++i];
    const std::string bad = std::string("invalid value '") + v + "' for " + a;
    if (a == "--scene") {
      if (std::strlen(v) != 1 || std::strchr("ABC", v[0]) == nullptr) {
        return usage_error(bad + " (A, B or C)");
      }
      scenes.push_back(v[0]);
    } else if (a == "--motion") {
      motions.emplace_back(v);
    } else if (a == "--whole-body") {
#ifdef MCPC_LATENCY_MUJOCO
      whole_body.emplace_back(v);
#else
      return usage_error("--whole-body needs a build with MuJoCo (mcpc::mujoco)");
#endif
    } else if (a == "--trace") {
      trace = v;
    } else if (a == "--cycles") {
      // About 100 B per cycle are kept (the per-cycle minima, digests and extras): 1e7 cycles
      // need about 1 GB.
      if (!parse_int(v, 1, 10000000, cycles)) return usage_error(bad + " (1 to 1e7)");
    } else if (a == "--repeat") {
      if (!parse_int(v, 1, 100000, repeat)) return usage_error(bad + " (1 to 1e5)");
    } else if (a == "--cpu") {
      if (!parse_int(v, 0, CPU_SETSIZE - 1, rq.cpu)) return usage_error(bad + " (a CPU number)");
    } else if (a == "--fifo") {
      if (!parse_int(v, 1, 99, rq.fifo)) return usage_error(bad + " (1 to 99)");
    } else {
      double x = 0.0;
      if (!parse_double(v, x) || !(x > 0.0)) return usage_error(bad + " (a number > 0)");
      if (a == "--dt") {
        if (!(x >= 1e-4 && x <= 0.005)) {
          return usage_error(bad +
                             " (1e-4 to 0.005 s: at most the horizon period, at most 10 kHz)");
        }
        dt = x;
      } else if (a == "--max-ratio") {
        max_ratio = x;
      } else {
        max_us = x;
      }
    }
  }
  if (scenes.empty() && motions.empty() && whole_body.empty()) scenes = {'A', 'B', 'C'};

  // Build every workload first (allocates, may throw), then go real-time.
  std::vector<std::unique_ptr<Workload>> work;
  try {
    for (const char s : scenes)
      work.push_back(std::make_unique<SceneWorkload>(s, dt));
    for (const std::string& m : motions)
      work.push_back(std::make_unique<MotionWorkload>(m, dt));
#ifdef MCPC_LATENCY_MUJOCO
    for (const std::string& m : whole_body)
      work.push_back(std::make_unique<WholeBodyWorkload>(m, dt));
#endif
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcpc-latency: %s\n", e.what());
    return 1;
  }
  const std::string realtime = apply_realtime(rq);

  bool bound_exceeded = false;
  std::string runs;
  for (const auto& w : work) {
    const int n = cycles > 0 ? static_cast<int>(cycles) : w->default_cycles();
    const std::vector<const char*>& names = w->stages();
    const int kStages = static_cast<int>(names.size());
    // best[k * kStages + s]: minimum over the replays of stage s in cycle k.
    std::vector<double> best, row(kStages + kExtra), extra, digest;
    try {
      best.assign(static_cast<std::size_t>(n) * kStages, std::numeric_limits<double>::infinity());
      extra.assign(static_cast<std::size_t>(n) * kExtra, 0.0);
      digest.assign(static_cast<std::size_t>(n), 0.0);
    } catch (const std::bad_alloc&) {
      std::fprintf(stderr, "mcpc-latency: --cycles %d: not enough memory for the per-cycle times\n",
                   n);
      return 2;
    }
    bool deterministic = true;
    int not_ok = 0;
    for (long r = 0; r < repeat; ++r) {
      if (!w->reset()) {
        std::fprintf(stderr, "mcpc-latency: %s: reset() refused the initial state\n",
                     w->name().c_str());
        return 1;
      }
      for (int k = 0; k < n; ++k) {
        const bool ok = w->cycle(k, row.data());
        if (r == 0) not_ok += ok ? 0 : 1;
        double* b = &best[static_cast<std::size_t>(k) * kStages];
        for (int s = 0; s < kStages; ++s)
          b[s] = std::min(b[s], row[static_cast<std::size_t>(s)]);
        const double d = w->digest();
        if (r == 0) {
          digest[static_cast<std::size_t>(k)] = d;
          for (int e = 0; e < kExtra; ++e)
            extra[static_cast<std::size_t>(k) * kExtra + e] =
                row[static_cast<std::size_t>(kStages + e)];
        } else if (!(d == digest[static_cast<std::size_t>(k)])) {
          deterministic = false;
        }
      }
    }
    if (!trace.empty()) {
      const std::string path = trace + "_" + w->name() + ".csv";
      std::FILE* f = std::fopen(path.c_str(), "w");
      if (f == nullptr) {
        std::fprintf(stderr, "mcpc-latency: cannot write %s: %s\n", path.c_str(),
                     std::strerror(errno));
        return 1;
      }
      std::fprintf(f, "cycle");
      for (const char* s : names)
        std::fprintf(f, ",%s_us", s);
      std::fprintf(f, ",%s\n", kExtraNames);
      for (int k = 0; k < n; ++k) {
        std::fprintf(f, "%d", k);
        for (int s = 0; s < kStages; ++s)
          std::fprintf(f, ",%.3f", best[static_cast<std::size_t>(k) * kStages + s]);
        for (int e = 0; e < kExtra; ++e)
          std::fprintf(f, ",%g", extra[static_cast<std::size_t>(k) * kExtra + e]);
        std::fprintf(f, "\n");
      }
      std::fclose(f);
    }
    std::string stages;
    double update_p50 = 0.0, update_max = 0.0;
    std::vector<double> v(static_cast<std::size_t>(n));
    for (int s = 0; s < kStages; ++s) {
      int max_cycle = 0;
      for (int k = 0; k < n; ++k) {
        v[static_cast<std::size_t>(k)] = best[static_cast<std::size_t>(k) * kStages + s];
        if (v[static_cast<std::size_t>(k)] > v[static_cast<std::size_t>(max_cycle)]) max_cycle = k;
      }
      // Nearest rank (numpy's method="inverted_cdf"); p = 100: the maximum.
      const auto pct = [&](double p) {
        return math::percentile(v, p, math::PercentileMethod::kNearestRank);
      };
      const double p50 = pct(50.0), mx = pct(100.0);
      if (s == 0) {
        update_p50 = p50;
        update_max = mx;
      }
      char buf[256];
      std::snprintf(buf, sizeof(buf),
                    "%s\"%s\": {\"p50\": %.3f, \"p99\": %.3f, \"p999\": %.3f, \"max\": %.3f, "
                    "\"max_cycle\": %d}",
                    s == 0 ? "" : ", ", names[static_cast<std::size_t>(s)], p50, pct(99.0),
                    pct(99.9), mx, max_cycle);
      stages += buf;
    }
    const double ratio = update_max / update_p50;
    const bool over =
        (max_ratio > 0.0 && ratio > max_ratio) || (max_us > 0.0 && update_max > max_us);
    if (over) {
      std::fprintf(stderr, "mcpc-latency: %s: worst update() %.2f us = %.2f x the median %.2f us\n",
                   w->name().c_str(), update_max, ratio, update_p50);
    }
    bound_exceeded = bound_exceeded || over;
    char head[512];
    std::snprintf(head, sizeof(head),
                  "%s    {\"name\": %s, \"cycles\": %d, \"repeat\": %ld, \"dt\": %g, "
                  "\"deterministic\": %s, \"not_ok\": %d, \"worst_over_median\": %.3f,\n"
                  "     \"stages\": {",
                  runs.empty() ? "" : ",\n", json_string(w->name()).c_str(), n, repeat, dt,
                  deterministic ? "true" : "false", not_ok, ratio);
    runs += head + stages + "}}";
  }
  std::printf(
      "{\"tool\": \"mcpc-latency\", \"version\": \"%s\",\n \"realtime\": %s,\n \"runs\": "
      "[\n%s\n]}\n",
      mcpc::version(), realtime.c_str(), runs.c_str());
  return bound_exceeded ? 3 : 0;
}
