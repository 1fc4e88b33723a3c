// Fig. 4 (C): climbing a vertical ladder, 200 mm rungs, 75 mm deep.
// Runs examples/motions/ladder.yaml on the centroidal closed-loop plant; writes
// <out_dir>/ladder.csv. Plot: /usr/bin/python3 scripts/plot_scenario.py <out_dir>/ladder.csv
// <out_dir>/ladder.png
#include "common/scenario_example.hpp"

int main(int argc, char** argv) { return mcpc::examples::run(argc, argv, "ladder"); }
