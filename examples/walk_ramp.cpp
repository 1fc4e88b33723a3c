// Sec. V-B: bipedal walking on a ramp.
// Runs examples/motions/walk_ramp.yaml on the centroidal closed-loop plant; writes
// <out_dir>/walk_ramp.csv. Plot: /usr/bin/python3 scripts/plot_scenario.py <out_dir>/walk_ramp.csv
// <out_dir>/walk_ramp.png
#include "common/scenario_example.hpp"

int main(int argc, char** argv) { return mcpc::examples::run(argc, argv, "walk_ramp"); }
