// Shared main() body of the scenario examples: loads the motion file, runs it through the
// pipeline on the centroidal closed-loop plant, writes <out>/<name>.csv and prints a Table IV-style
// timing summary.  Usage of every scenario program:  <program> [out_dir] [motion.yaml]
#pragma once

#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "mcpc/motion/motion_file.hpp"
#include "mcpc/sim/scenario_simulation.hpp"

namespace mcpc::examples {

/// Runs the motion file examples/motions/`name`.yaml (or argv[2]) with the options its file
/// declares (sim::paper_scenario_options).
inline int run(int argc, char** argv, const std::string& name) {
  const std::string out_dir = argc > 1 ? argv[1] : ".";
  const std::string file =
      argc > 2 ? argv[2] : std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + name + ".yaml";
  try {
    const motion::Motion m = motion::load_motion_file(file);
    const sim::ScenarioOptions opt = sim::paper_scenario_options(m);
    std::filesystem::create_directories(out_dir);
    const sim::ScenarioResult r = sim::run_scenario(m, opt);
    const std::string csv = out_dir + "/" + name + ".csv";
    sim::write_csv(r, csv);
    std::printf("%s: %s\n", name.c_str(), m.description.c_str());
    std::printf("  %d cycles, %d not ok; max |c^a - c^d| %.2f mm; final |c^a - c^ref| %.2f mm\n",
                r.steps, r.not_ok, 1e3 * r.max_tracking_error, 1e3 * r.final_reference_error);
    if (!m.centroidal_only) {
      std::printf("  worst applied wrench outside its cone: %.2g (relative)\n",
                  r.max_cone_distance_rel);
    }
    if (r.min_zmp_projected_margin < 1e9) {
      std::printf(
          "  feet-only ZMP margin: projected %.1f mm (inner-margin polygon), planned %.1f mm"
          " (soles)\n",
          1e3 * r.min_zmp_projected_margin, 1e3 * r.min_zmp_planned_margin);
    }
    sim::print_timing_table(r);
    std::printf("  log: %s\n", csv.c_str());
    return r.not_ok == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
    return 2;
  }
}

}  // namespace mcpc::examples
