// Fig. 4 (D): both feet swing forward while both hands rest on 500 mm supports.
// Runs examples/motions/hands_support_swing.yaml on the centroidal closed-loop plant; writes
// <out_dir>/hands_support_swing.csv. Plot: /usr/bin/python3 scripts/plot_scenario.py
// <out_dir>/hands_support_swing.csv <out_dir>/hands_support_swing.png
#include "common/scenario_example.hpp"

int main(int argc, char** argv) { return mcpc::examples::run(argc, argv, "hands_support_swing"); }
