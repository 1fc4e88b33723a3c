// Fig. 8: cartwheel, centroidal trajectory generation only (no plant).
// Runs examples/motions/cartwheel.yaml on the centroidal closed-loop plant; writes
// <out_dir>/cartwheel.csv. Plot: /usr/bin/python3 scripts/plot_scenario.py <out_dir>/cartwheel.csv
// <out_dir>/cartwheel.png
#include "common/scenario_example.hpp"

int main(int argc, char** argv) { return mcpc::examples::run(argc, argv, "cartwheel"); }
