// Fig. 3: bipedal walking on flat ground, 300 mm stride.
// Runs examples/motions/walk_flat.yaml on the centroidal closed-loop plant; writes
// <out_dir>/walk_flat.csv. Plot: /usr/bin/python3 scripts/plot_scenario.py <out_dir>/walk_flat.csv
// <out_dir>/walk_flat.png
#include "common/scenario_example.hpp"

int main(int argc, char** argv) { return mcpc::examples::run(argc, argv, "walk_flat"); }
