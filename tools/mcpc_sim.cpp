// mcpc-sim: runs a motion file full body on the mcpc humanoid in MuJoCo, the controller seeing only
// encoders, F/T sensors and the IMU, and prints one JSON object with the run's figures.
//
//   mcpc-sim [--robot ROBOT.yaml] MOTION.yaml [--out DIR] [--push T,VX,VY] [--mass-error E]
//            [--noise] [--no-feedback] [--duration S] [--video] [--seed N] [--model-dir DIR]
//            [--no-plots] [--terrain SEED,HEIGHT,TILT] [--no-damping] [--html DIR]
//            [--mpc-rate HZ [--mpc-steps N] [--mpc-horizon S]] [--planner preview|mpc]
//
// Exit status (docs/mujoco.md): 0 the motion was performed (no fall, the whole run, final
// |c - c^ref| within --com-tolerance, every figure finite), 1 the robot fell, 2 bad input (the
// message names the file, line and key, or the flag), 3 standing but the motion was not
// performed, 4 the simulation diverged. stdout holds only the JSON summary.
//
// The output files are named after the motion file (its name without the folder and extension,
// characters outside [A-Za-z0-9_.-] replaced by '_'), never after the motion's `name:`, so no
// input chooses a path outside --out; the plot script runs without a shell.
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"
#include "mcpc/mujoco/replay.hpp"
#include "mcpc/sim/child_process.hpp"

#ifndef MCPC_SCRIPT_DIRS
#define MCPC_SCRIPT_DIRS ""
#endif

namespace {

constexpr const char* kUsage =
    "usage: mcpc-sim [--robot ROBOT.yaml] MOTION.yaml [--out DIR] [--push T,VX,VY]\n"
    "                [--mass-error E] [--noise] [--no-feedback] [--duration S] [--video]\n"
    "                [--seed N] [--model-dir DIR] [--no-plots] [--knows-moving]\n"
    "                [--fault KIND,T,D[,INDEX,MAGNITUDE]] [--angular-momentum-task]\n"
    "                [--terrain SEED,HEIGHT,TILT] [--no-damping] [--html DIR]\n"
    "                [--html-rate HZ] [--mpc-rate HZ [--mpc-steps N] [--mpc-horizon S]]\n"
    "                [--planner preview|mpc]\n"
    "  Runs MOTION full body on a robot in MuJoCo and prints a JSON summary.\n"
    "  --robot FILE     robot description (docs/robots.md; default: the mcpc humanoid)\n"
    "  --out DIR        write DIR/<stem>.csv, <stem>.png (plots), <stem>_filmstrip.png, where\n"
    "                   <stem> is MOTION's file name without its extension\n"
    "  --push T,VX,VY   change the CoM velocity by (VX, VY) m/s at time T s\n"
    "  --mass-error E   the controller plans with (1 + E) times the robot's mass\n"
    "  --noise          F/T, IMU and encoder noise and bias (docs/mujoco.md)\n"
    "  --no-feedback    centroidal feedback off (eq. 11: dw = 0)\n"
    "  --no-damping     damping control off (eq. 15: K_f = 0 for every limb, p^c = p^d)\n"
    "  --terrain S,H,T  uneven floors the controller does not know: every foothold support\n"
    "                   but the first ones raised or lowered by up to H m and tilted by up to\n"
    "                   T deg, drawn from seed S (docs/mujoco.md, \"Uneven floors\")\n"
    "  --duration S     simulated time from the motion's start [s] (default: its end + 1.5 s)\n"
    "  --video          also write DIR/<stem>.mp4 (ffmpeg)\n"
    "  --html DIR       write a browser replay of the run into DIR: open DIR/index.html from\n"
    "                   disk (docs/viewer.md)\n"
    "  --html-rate HZ   frames per second of the replay (default 50)\n"
    "  --knows-moving   the controller gets the moving contacts' poses (default: nominal only)\n"
    "  --mpc-rate HZ    the constrained centroidal MPC (N = --mpc-steps intervals over\n"
    "                   --mpc-horizon s, default 20 over 3 s) replanned at HZ and at every\n"
    "                   contact change feeds the planner's references (docs/mpc.md)\n"
    "  --planner P      the centroidal planner: preview (the paper's, default) or mpc (the\n"
    "                   constrained MPC in its place, replanned every control period, or at\n"
    "                   --mpc-rate HZ >= 1 / --mpc-horizon, from r^d; docs/mpc.md)\n"
    "  --fault K,T,D,.. sensor fault from T s for D s: ft_spike (INDEX limb, MAGNITUDE N),\n"
    "                   imu_nan, frozen_encoder (INDEX joint), dropped_cycles,\n"
    "                   encoder_bias (INDEX joint, MAGNITUDE rad)\n"
    "  --angular-momentum-task  IK angular momentum task on (paper Sec. V-F)\n"
    "  --angular-momentum-weight W  the task with weight W [1/(kg m^2/s)^2]\n"
    "  --com-tolerance M  largest final |c - c^ref| of a performed motion [m] (default 0.05)\n"
    "  exit status: 0 performed, 1 fell, 2 bad input, 3 standing but not performed (CoM\n"
    "               too far from the reference at the end, or a figure not finite),\n"
    "               4 the simulation diverged\n";

[[noreturn]] void bad(const std::string& what) {
  std::fprintf(stderr, "mcpc-sim: %s\n%s", what.c_str(), kUsage);
  std::exit(2);
}

double number(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
    bad(flag + ": '" + text + "' is not a finite number");
  }
  return v;
}

std::vector<double> numbers(const std::string& flag, const std::string& text, std::size_t n) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string part =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    out.push_back(number(flag, part));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (out.size() != n)
    bad(flag + ": expected " + std::to_string(n) + " comma-separated numbers, got '" + text + "'");
  return out;
}

bool make_dir(const std::string& d) {
  std::string path;
  for (std::size_t i = 0; i <= d.size(); ++i) {
    if (i == d.size() || d[i] == '/') {
      if (!path.empty()) {
        if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) return false;
      }
    }
    if (i < d.size()) path += d[i];
  }
  return true;
}

std::string find_plot_script() {
  std::string dirs = MCPC_SCRIPT_DIRS;  // ':'-separated
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t sep = dirs.find(':', start);
    const std::string dir =
        dirs.substr(start, sep == std::string::npos ? std::string::npos : sep - start);
    const std::string p = dir + "/plot_humanoid.py";
    struct stat st;
    if (!dir.empty() && ::stat(p.c_str(), &st) == 0) return p;
    if (sep == std::string::npos) break;
    start = sep + 1;
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  std::string motion_path, out_dir = "out", html_dir;
  double html_rate = 50.0;
  mcpc::sim::HumanoidSimOptions opt;
  bool video = false, plots = true, feedback = true, damping = true, momentum_task = false;
  double momentum_weight = 0.0, com_tolerance = 0.05;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) bad(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--out") {
      out_dir = value();
    } else if (a == "--push") {
      const std::vector<double> p = numbers(a, value(), 3);
      if (p[0] < 0.0) bad("--push: the time must be >= 0 s");
      if (std::hypot(p[1], p[2]) > opt.kMaxPush) bad("--push: at most 10 m/s");
      opt.push_time = p[0];
      opt.push = mcpc::Vector3d(p[1], p[2], 0.0);
    } else if (a == "--mass-error") {
      opt.mass_error = number(a, value());
      if (!(opt.mass_error > -0.9 && opt.mass_error < 10.0))
        bad("--mass-error: must be in (-0.9, 10)");
    } else if (a == "--noise") {
      opt.sensor_noise = true;
    } else if (a == "--no-feedback") {
      feedback = false;
    } else if (a == "--no-damping") {
      damping = false;
    } else if (a == "--terrain") {
      const std::vector<double> p = numbers(a, value(), 3);
      if (p[0] < 0 || p[0] > 9e15 || p[0] != static_cast<double>(static_cast<long long>(p[0])))
        bad("--terrain: SEED must be a non-negative integer");
      opt.terrain.seed = static_cast<std::uint64_t>(p[0]);
      opt.terrain.height = p[1];
      opt.terrain.tilt_deg = p[2];
      try {
        opt.terrain.validate("--terrain");
      } catch (const std::invalid_argument& e) {
        bad(e.what());
      }
    } else if (a == "--fault") {
      const std::string v = value();
      const std::size_t comma = v.find(',');
      if (comma == std::string::npos) bad("--fault: expected KIND,T,D[,INDEX,MAGNITUDE]");
      try {
        opt.fault.kind = mcpc::sim::sensor_fault_kind(v.substr(0, comma));
      } catch (const std::invalid_argument& e) {
        bad(std::string("--fault: ") + e.what());
      }
      const std::string rest = v.substr(comma + 1);
      const std::size_t parts =
          static_cast<std::size_t>(std::count(rest.begin(), rest.end(), ',')) + 1;
      if (parts != 2 && parts != 4) bad("--fault: expected KIND,T,D[,INDEX,MAGNITUDE]");
      const std::vector<double> p = numbers(a, rest, parts);
      if (p[0] < 0.0 || !(p[1] > 0.0)) bad("--fault: T must be >= 0 s and D > 0 s");
      opt.fault.time = p[0];
      opt.fault.duration = p[1];
      if (parts == 4) {
        if (p[2] < 0 || p[2] != static_cast<double>(static_cast<int>(p[2])))
          bad("--fault: INDEX must be a non-negative integer");
        opt.fault.index = static_cast<int>(p[2]);
        opt.fault.magnitude = p[3];
      }
    } else if (a == "--angular-momentum-task") {
      momentum_task = true;
    } else if (a == "--angular-momentum-weight") {
      momentum_task = true;
      momentum_weight = number(a, value());
      if (!(momentum_weight > 0.0)) bad("--angular-momentum-weight: must be > 0");
    } else if (a == "--knows-moving") {
      opt.controller_knows_environment_motion = true;
    } else if (a == "--mpc-rate") {
      opt.mpc_rate = number(a, value());
      if (!(opt.mpc_rate > 0.0 && opt.mpc_rate <= 1000.0))
        bad("--mpc-rate: must be in (0, 1000] Hz");
    } else if (a == "--planner") {
      const std::string p = value();
      if (p == "preview") {
        opt.planner = mcpc::sim::CentroidalPlannerKind::kPreview;
      } else if (p == "mpc") {
        opt.planner = mcpc::sim::CentroidalPlannerKind::kMpc;
      } else {
        bad("--planner: '" + p + "' is not one of preview, mpc");
      }
    } else if (a == "--mpc-steps") {
      const double n = number(a, value());
      if (!(n >= 1.0 && n <= 250.0) || n != std::floor(n))
        bad("--mpc-steps: must be an integer in [1, 250]");
      opt.mpc_steps = static_cast<int>(n);
    } else if (a == "--mpc-horizon") {
      opt.mpc_horizon = number(a, value());
      if (!(opt.mpc_horizon > 0.0 && opt.mpc_horizon <= 60.0))
        bad("--mpc-horizon: must be in (0, 60] s");
    } else if (a == "--duration") {
      opt.duration = number(a, value());
      if (!(opt.duration > 0.0 && opt.duration <= opt.kMaxDuration))
        bad("--duration: must be in (0, 3600] s");
    } else if (a == "--html") {
      html_dir = value();
      if (html_dir.empty()) bad("--html: needs a folder");
    } else if (a == "--html-rate") {
      html_rate = number(a, value());
      if (!(html_rate > 0.0 && html_rate <= 1000.0)) bad("--html-rate: must be in (0, 1000] Hz");
    } else if (a == "--video") {
      video = true;
    } else if (a == "--seed") {
      const double s = number(a, value());
      if (s < 0 || s != static_cast<double>(static_cast<long long>(s)))
        bad("--seed: a non-negative integer");
      opt.seed = static_cast<std::uint64_t>(s);
    } else if (a == "--robot") {
      opt.robot = value();
    } else if (a == "--model-dir") {
      opt.model_dir = value();
    } else if (a == "--com-tolerance") {
      com_tolerance = number(a, value());
      if (!(com_tolerance > 0.0)) bad("--com-tolerance: must be > 0 m");
    } else if (a == "--no-plots") {
      plots = false;
    } else if (!a.empty() && a[0] == '-') {
      bad("unknown flag '" + a + "'");
    } else if (motion_path.empty()) {
      motion_path = a;
    } else {
      bad("more than one motion file ('" + motion_path + "', '" + a + "')");
    }
  }
  if (motion_path.empty()) bad("no motion file given");
  if (opt.planner == mcpc::sim::CentroidalPlannerKind::kMpc && opt.mpc_rate > 0.0 &&
      1.0 / opt.mpc_rate > opt.mpc_horizon) {
    bad("--mpc-rate: with --planner mpc, 0 < 1 / HZ <= --mpc-horizon (" +
        std::to_string(opt.mpc_horizon) + " s): a plan is not played beyond its horizon");
  }

  mcpc::motion::Motion motion;
  try {
    motion = mcpc::motion::load_motion_file(motion_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcpc-sim: %s\n", e.what());
    return 2;
  }
  if (!make_dir(out_dir)) {
    std::fprintf(stderr, "mcpc-sim: --out: cannot create '%s': %s\n", out_dir.c_str(),
                 std::strerror(errno));
    return 2;
  }
  // Fail before the run, not after it, when the output cannot be written.
  const std::string base = out_dir + "/" + mcpc::sim::output_file_stem(motion_path);
  {
    std::FILE* probe = std::fopen((base + ".csv").c_str(), "w");
    if (!probe) {
      std::fprintf(stderr, "mcpc-sim: --out: cannot write '%s.csv': %s\n", base.c_str(),
                   std::strerror(errno));
      return 2;
    }
    std::fclose(probe);
  }
  opt.controller = mcpc::sim::humanoid_controller_params(motion);
  opt.controller.controller.feedback_enabled = feedback;
  if (!damping) {  // eq. (15) with K_f = 0: the displacement stays at zero, p^c = p^d
    for (mcpc::DampingLimbParams& l : opt.controller.controller.damping.limbs) {
      l.contact.kf.setZero();
      l.non_contact.kf.setZero();
    }
  }
  if (momentum_task) {
    opt.controller.angular_momentum_weight =
        momentum_weight > 0.0 ? mcpc::Vector3d::Constant(momentum_weight)
                              : mcpc::WholeBodyControllerParams::angular_momentum_task_weight();
  }
  opt.filmstrip_path = base + "_filmstrip.png";
  std::string viewer_dir;
  if (!html_dir.empty()) {
    viewer_dir = mcpc::sim::default_viewer_dir();
    if (viewer_dir.empty()) {  // before the run, not after it
      std::fprintf(stderr,
                   "mcpc-sim: --html: the viewer is not built (viewer/: needs node and npm, "
                   "docs/viewer.md; or set MCPC_VIEWER_DIR)\n");
      return 2;
    }
    opt.replay_rate = html_rate;
  }
  if (video) opt.video_path = base + ".mp4";
  mcpc::sim::HumanoidRunResult r;
  try {
    r = mcpc::sim::run_humanoid(motion, opt);
    mcpc::sim::write_humanoid_csv(r, base + ".csv");
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "mcpc-sim: %s: %s\n", motion_path.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcpc-sim: %s\n", e.what());
    return 2;
  }
  const std::string summary = mcpc::sim::humanoid_summary_json(r, com_tolerance);
  std::printf("%s\n", summary.c_str());
  if (r.replay) {
    try {
      mcpc::sim::write_replay(*r.replay, html_dir, mcpc::sim::output_file_stem(motion_path),
                              summary, viewer_dir);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "mcpc-sim: --html: %s\n", e.what());
      return 2;
    }
  }
  if (plots) {
    const std::string script = find_plot_script();
    if (script.empty()) {
      std::fprintf(stderr, "mcpc-sim: plot_humanoid.py not found, no plots written\n");
    } else {
      const std::vector<std::string> cmd = {"/usr/bin/python3", script, base + ".csv",
                                            base + ".png"};
      if (mcpc::sim::run_command(cmd) != 0) {
        std::fprintf(stderr,
                     "mcpc-sim: plotting failed (needs Debian's python3-matplotlib): "
                     "/usr/bin/python3 %s %s.csv %s.png\n",
                     script.c_str(), base.c_str(), base.c_str());
      }
    }
  }
  std::fflush(stdout);
  switch (mcpc::sim::humanoid_outcome(r, com_tolerance)) {
    case mcpc::sim::HumanoidOutcome::kPerformed:
      return 0;
    case mcpc::sim::HumanoidOutcome::kFell:
      return 1;
    case mcpc::sim::HumanoidOutcome::kNotPerformed:
      return 3;
    case mcpc::sim::HumanoidOutcome::kDiverged:
      return 4;
  }
  return 4;
}
