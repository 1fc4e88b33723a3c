// Fig. 4 (E): balancing on floors and walls moving +-20 mm / +-2 deg.
// Runs examples/motions/moving_floors.yaml on the centroidal closed-loop plant; writes
// <out_dir>/moving_floors.csv. Plot: /usr/bin/python3 scripts/plot_scenario.py
// <out_dir>/moving_floors.csv <out_dir>/moving_floors.png
#include "common/scenario_example.hpp"

int main(int argc, char** argv) { return mcpc::examples::run(argc, argv, "moving_floors"); }
