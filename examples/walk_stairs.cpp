// Sec. V-B: bipedal walking up stairs.
// Runs examples/motions/walk_stairs.yaml on the centroidal closed-loop plant; writes
// <out_dir>/walk_stairs.csv. Plot: /usr/bin/python3 scripts/plot_scenario.py
// <out_dir>/walk_stairs.csv <out_dir>/walk_stairs.png
#include "common/scenario_example.hpp"

int main(int argc, char** argv) { return mcpc::examples::run(argc, argv, "walk_stairs"); }
