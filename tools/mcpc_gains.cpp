// mcpc-gains: prints the preview-control gains of one axis of the centroidal planner as JSON, so
// a new robot can be tuned with numbers instead of "magic" gains.
//
//   mcpc-gains --inertia 105 --dt 0.005 --horizon 2.0 --q-pos 2e2 --q-wrench 5e-4 --r-jerk 1e-8
//
// The axis is the jerk-input triple integrator of eq. (3) / (7) with output [p, inertia * p''];
// keys: K (feedback gain on [p, p', p'']), F (per preview step i = 1..N: [position gain, wrench
// gain]), residual (relative DARE residual), iterations (doubling steps), spectral_radius (of the
// closed loop A - B K). Exit code 0 on success, 2 on bad arguments, 1 if the Riccati solve fails
// (including a result whose relative residual is above 1e-6: weights too far apart).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "mcpc/preview/preview_controller.hpp"

namespace {

const char* kUsage =
    "usage: mcpc-gains --inertia M [--dt S] [--horizon S] [--q-pos Q] [--q-wrench Q] [--r-jerk R]\n"
    "  --inertia   mass [kg] of a linear axis or I_* [kg m^2] of an angular axis (required)\n"
    "  --dt        horizon sampling period Delta tau [s]          (default 0.005, Table I)\n"
    "  --horizon   preview horizon [s]; N = horizon / dt samples (default 2.0, Table I)\n"
    "  --q-pos     weight of the position error, > 0               (default 2e2, Table I Q_L)\n"
    "  --q-wrench  weight of the resultant force / moment error    (default 5e-4, Table I Q_L)\n"
    "  --r-jerk    weight of the jerk input                        (default 1e-8, Table I R_L)\n"
    "Prints JSON with K, F, residual, iterations and spectral_radius.\n";

int usage_error(const std::string& why) {
  std::fprintf(stderr, "mcpc-gains: %s\n%s", why.c_str(), kUsage);
  return 2;
}

bool parse_number(const char* text, double& out) {
  errno = 0;
  char* end = nullptr;
  out = std::strtod(text, &end);
  return errno == 0 && end != text && *end == '\0' && std::isfinite(out);
}

}  // namespace

int main(int argc, char** argv) {
  double inertia = -1.0, dt = 0.005, horizon = 2.0, q_pos = 2e2, q_wrench = 5e-4, r_jerk = 1e-8;
  bool have_inertia = false;
  struct Option {
    const char* name;
    double* value;
    bool positive;  // strictly positive (else non-negative)
  };
  // --q-pos must be > 0: without a position weight the position and velocity are unobservable in
  // the cost and the Riccati equation has no stabilizing solution.
  const Option options[] = {{"--inertia", &inertia, true},    {"--dt", &dt, true},
                            {"--horizon", &horizon, true},    {"--q-pos", &q_pos, true},
                            {"--q-wrench", &q_wrench, false}, {"--r-jerk", &r_jerk, true}};
  if (argc == 1) return usage_error("missing arguments");
  for (int i = 1; i < argc; i += 2) {  // an option and its value
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    const Option* opt = nullptr;
    for (const Option& o : options) {
      if (std::strcmp(argv[i], o.name) == 0) opt = &o;
    }
    if (opt == nullptr) return usage_error(std::string("unknown argument '") + argv[i] + "'");
    if (i + 1 >= argc) return usage_error(std::string(opt->name) + " needs a value");
    double v = 0.0;
    if (!parse_number(argv[i + 1], v) || (opt->positive ? !(v > 0.0) : !(v >= 0.0))) {
      return usage_error(std::string("invalid value '") + argv[i + 1] + "' for " + opt->name +
                         (opt->positive ? " (a finite number > 0)" : " (a finite number >= 0)"));
    }
    *opt->value = v;
    if (opt->value == &inertia) have_inertia = true;
  }
  if (!have_inertia) return usage_error("--inertia is required");
  const double steps = std::round(horizon / dt);
  if (steps < 1.0 || steps > 1e6) return usage_error("--horizon / --dt must give 1 to 1e6 steps");

  using Controller = mcpc::PreviewController<3, 1, 2>;
  Controller::Params p;
  p.q = Eigen::Vector2d(q_pos, q_wrench).asDiagonal();
  p.r << r_jerk;
  p.dt = dt;
  p.horizon = static_cast<int>(steps);
  try {
    const Controller c(mcpc::triple_integrator(inertia), p);
    const auto& k = c.feedback_gain();
    std::printf("{\n  \"inertia\": %.17g,\n  \"dt\": %.17g,\n  \"horizon_steps\": %d,\n", inertia,
                dt, p.horizon);
    std::printf("  \"K\": [%.17g, %.17g, %.17g],\n  \"F\": [", k(0), k(1), k(2));
    for (int i = 1; i <= p.horizon; ++i) {
      const auto f = c.preview_gain(i);
      std::printf("%s[%.17g, %.17g]", i == 1 ? "" : ", ", f(0, 0), f(0, 1));
    }
    std::printf(
        "],\n  \"residual\": %.17g,\n  \"iterations\": %d,\n  \"spectral_radius\": %.17g\n}\n",
        c.riccati().residual, c.riccati().iterations, c.riccati().spectral_radius);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "mcpc-gains: %s\n", e.what());
    return 1;
  }
  return 0;
}
