// Fig. 4 (B): climbing four 150 mm steps holding the handrails.
// Runs examples/motions/handrail_stairs.yaml on the centroidal closed-loop plant; writes
// <out_dir>/handrail_stairs.csv. Plot: /usr/bin/python3 scripts/plot_scenario.py
// <out_dir>/handrail_stairs.csv <out_dir>/handrail_stairs.png
#include "common/scenario_example.hpp"

int main(int argc, char** argv) { return mcpc::examples::run(argc, argv, "handrail_stairs"); }
