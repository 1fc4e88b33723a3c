// Fig. 4 (A): stepping on 25 deg scaffold boards with one hand on a vertical wall.
// Runs examples/motions/scaffold_wall.yaml on the centroidal closed-loop plant; writes
// <out_dir>/scaffold_wall.csv. Plot: /usr/bin/python3 scripts/plot_scenario.py
// <out_dir>/scaffold_wall.csv <out_dir>/scaffold_wall.png
#include "common/scenario_example.hpp"

int main(int argc, char** argv) { return mcpc::examples::run(argc, argv, "scaffold_wall"); }
