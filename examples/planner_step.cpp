// Example: the 6-DoF centroidal preview planner (eq. 3-7) following a piecewise-constant CoM
// reference, as the paper's references are (Sec. V-B). Writes a CSV with the reference, the plan
// and the planned resultant wrench; scripts/plot_planner_step.py turns it into a PNG.
//
//   planner_step [out.csv]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mcpc/mcpc.hpp>

int main(int argc, char** argv) {
  const char* path = argc > 1 ? argv[1] : "planner_step.csv";
  std::FILE* csv = std::fopen(path, "w");
  if (csv == nullptr) {
    std::fprintf(stderr, "cannot write %s\n", path);
    return 1;
  }
  mcpc::CentroidalPlanner planner;  // Table I defaults: m = 105 kg, N_h = 400, 5 ms horizon
  mcpc::CentroidalPlanState start;
  start.com = {0.0, 0.0, 0.95};
  planner.reset(start);

  // Step the CoM 0.15 m forward at t = 1 s, 0.1 m to the left at 2.5 s, and lower it by 5 cm
  // at 4 s; yaw 0.2 rad at 3 s.
  auto reference = [](double t) {
    mcpc::CentroidalReference r;
    r.com = {t < 1.0 ? 0.0 : 0.15, t < 2.5 ? 0.0 : 0.1, t < 4.0 ? 0.95 : 0.90};
    r.euler = {0.0, 0.0, t < 3.0 ? 0.0 : 0.2};
    return r;
  };
  std::fprintf(csv, "t,ref_x,ref_y,ref_z,ref_yaw,x,y,z,yaw,vx,vy,vz,fx,fy,fz,nz,status\n");
  double worst_us = 0.0;
  for (int k = 0; k < 3000; ++k) {  // 6 s at the 2 ms control period
    while (planner.needs_reference())
      planner.push_reference(reference(planner.next_reference_time()));
    const auto t0 = std::chrono::steady_clock::now();
    const mcpc::PlannerOutput& out = planner.update();
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    worst_us = std::max(worst_us, us);
    const auto ref = reference(out.time);
    const auto& p = out.planned;
    const auto& w = out.resultant_wrench;
    std::fprintf(
        csv, "%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.3f,%.3f,%.3f,%.4f,%d\n",
        out.time, ref.com.x(), ref.com.y(), ref.com.z(), ref.euler.z(), p.com.x(), p.com.y(),
        p.com.z(), p.euler.z(), p.com_vel.x(), p.com_vel.y(), p.com_vel.z(), w(0), w(1), w(2), w(5),
        static_cast<int>(out.status));
  }
  std::fclose(csv);
  const auto final_state = planner.state();
  std::printf("planner_step: wrote %s (3000 steps, worst step %.1f us)\n", path, worst_us);
  std::printf("final CoM (%.6f, %.6f, %.6f) m, yaw %.6f rad\n", final_state.com.x(),
              final_state.com.y(), final_state.com.z(), final_state.euler.z());
  return 0;
}
