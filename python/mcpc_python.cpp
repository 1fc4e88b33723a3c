// Python bindings (pybind11): module `mcpc`, numpy arrays in and out. Not real-time code: every
// call allocates its result arrays. What is bound and why: README "Python"; tests in
// tests/python/.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/config/version.hpp"
#include "mcpc/contact/contact.hpp"
#include "mcpc/contact/contact_set.hpp"
#include "mcpc/contact/wrench_distribution.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/preview/centroidal_planner.hpp"
#include "mcpc/sim/scenario_simulation.hpp"
#ifdef MCPC_PYTHON_HUMANOID
#include "mcpc/mujoco/humanoid_simulation.hpp"
#endif

namespace py = pybind11;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A (rows, cols) float64 array (cols = 0: shape (rows,)), zero-filled.
Array zeros(py::ssize_t rows, py::ssize_t cols = 0) {
  Array a = cols > 0 ? Array(std::vector<py::ssize_t>{rows, cols})
                     : Array(std::vector<py::ssize_t>{rows});
  std::fill(a.mutable_data(), a.mutable_data() + a.size(), 0.0);
  return a;
}

template <typename Vec>
void put_row(Array& a, py::ssize_t row, const Vec& v) {
  double* d = a.mutable_data() + row * a.shape(1);
  for (Eigen::Index i = 0; i < v.size(); ++i)
    d[i] = v(i);
}

mcpc::Vector3d vec3(const Array& a, const char* what) {
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw std::invalid_argument(std::string(what) + ": shape (3,)");
  return {a.data()[0], a.data()[1], a.data()[2]};
}

mcpc::Vector6d vec6(const Array& a, const char* what) {
  if (a.ndim() != 1 || a.shape(0) != 6)
    throw std::invalid_argument(std::string(what) + ": shape (6,)");
  mcpc::Vector6d v;
  for (int i = 0; i < 6; ++i)
    v(i) = a.data()[i];
  return v;
}

mcpc::Matrix3d mat3(const Array& a, const char* what) {
  if (a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3)
    throw std::invalid_argument(std::string(what) + ": shape (3, 3)");
  mcpc::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      m(r, c) = a.data()[3 * r + c];
  return m;
}

/// Rows of an (n, 3) array (n >= 1).
std::vector<mcpc::Vector3d> rows3(const Array& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 3 || a.shape(0) < 1)
    throw std::invalid_argument(std::string(what) + ": shape (n, 3), n >= 1");
  std::vector<mcpc::Vector3d> out;
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    out.emplace_back(a.data()[3 * i], a.data()[3 * i + 1], a.data()[3 * i + 2]);
  return out;
}

Array from3(const mcpc::Vector3d& v) {
  Array a = zeros(3);
  std::memcpy(a.mutable_data(), v.data(), 3 * sizeof(double));
  return a;
}

Array from6(const mcpc::Vector6d& v) {
  Array a = zeros(6);
  std::memcpy(a.mutable_data(), v.data(), 6 * sizeof(double));
  return a;
}

mcpc::CentroidalPlannerParams planner_params(const py::kwargs& kw) {
  mcpc::CentroidalPlannerParams p;
  for (const auto& item : kw) {
    const std::string key = py::str(item.first);
    const py::handle v = item.second;
    if (key == "mass")
      p.mass = v.cast<double>();
    else if (key == "inertia")
      p.inertia = vec3(v.cast<Array>(), "inertia");
    else if (key == "q_linear_position")
      p.q_linear_position = v.cast<double>();
    else if (key == "q_linear_wrench")
      p.q_linear_wrench = v.cast<double>();
    else if (key == "r_linear")
      p.r_linear = v.cast<double>();
    else if (key == "q_angular_position")
      p.q_angular_position = v.cast<double>();
    else if (key == "q_angular_wrench")
      p.q_angular_wrench = v.cast<double>();
    else if (key == "r_angular")
      p.r_angular = v.cast<double>();
    else if (key == "horizon_dt")
      p.horizon_dt = v.cast<double>();
    else if (key == "horizon_steps")
      p.horizon_steps = v.cast<int>();
    else if (key == "control_dt")
      p.control_dt = v.cast<double>();
    else
      throw std::invalid_argument("plan: unknown planner parameter '" + key + "'");
  }
  return p;
}

// A vector or matrix for an error message: [a, b, c] or [[a, b], [c, d]].
template <typename Derived>
std::string text(const Eigen::MatrixBase<Derived>& m) {
  std::ostringstream os;
  os.precision(17);
  const bool rows = m.rows() > 1 && m.cols() > 1;
  os << '[';
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    if (rows) os << (r > 0 ? ", [" : "[");
    for (Eigen::Index k = 0; k < m.cols(); ++k) {
      if (k > 0 || (!rows && r > 0)) os << ", ";
      os << m(r, k);
    }
    if (rows) os << ']';
  }
  os << ']';
  return os.str();
}

/// The planner (eq. 3-7) from `initial_com` at rest, following references sampled on the
/// horizon grid (row i at t = i * horizon_dt; the last row is held after the end), for `steps`
/// control periods. Returns the logs as arrays.
py::dict plan(const Array& reference_com, int steps, const Array& initial_com,
              const py::object& reference_euler, const py::kwargs& kw) {
  const std::vector<mcpc::Vector3d> com_ref = rows3(reference_com, "reference_com");
  std::vector<mcpc::Vector3d> euler_ref(com_ref.size(), mcpc::Vector3d::Zero());
  if (!reference_euler.is_none()) {
    euler_ref = rows3(reference_euler.cast<Array>(), "reference_euler");
    if (euler_ref.size() != com_ref.size())
      throw std::invalid_argument("plan: reference_euler needs as many rows as reference_com");
  }
  if (steps < 1) throw std::invalid_argument("plan: steps >= 1");
  mcpc::CentroidalPlanner planner(planner_params(kw));  // validates, throws ValueError
  mcpc::CentroidalPlanState start;
  start.com = vec3(initial_com, "initial_com");
  if (!planner.reset(start)) {
    throw std::invalid_argument("plan: initial_com = " + text(start.com) +
                                " must be finite (the planner refused it)");
  }
  Array t = zeros(steps), com = zeros(steps, 3), com_vel = zeros(steps, 3),
        com_acc = zeros(steps, 3), euler = zeros(steps, 3), wrench = zeros(steps, 6),
        contact = zeros(steps, 6), jerk = zeros(steps, 6);
  py::array_t<int> status(steps);
  const py::ssize_t last = static_cast<py::ssize_t>(com_ref.size()) - 1;
  const double dt = planner.params().horizon_dt;
  for (int k = 0; k < steps; ++k) {
    while (planner.needs_reference()) {
      // next_reference_time() = i * horizon_dt: the sample's row
      const double i = planner.next_reference_time() / dt;
      const auto row = std::min<py::ssize_t>(last, static_cast<py::ssize_t>(i + 0.5));
      mcpc::CentroidalReference r;
      r.com = com_ref[static_cast<std::size_t>(row)];
      r.euler = euler_ref[static_cast<std::size_t>(row)];
      planner.push_reference(r);
    }
    const mcpc::PlannerOutput& out = planner.update();
    t.mutable_data()[k] = out.time;
    put_row(com, k, out.planned.com);
    put_row(com_vel, k, out.planned.com_vel);
    put_row(com_acc, k, out.planned.com_acc);
    put_row(euler, k, out.planned.euler);
    put_row(wrench, k, out.resultant_wrench);
    put_row(contact, k, out.contact_wrench);
    put_row(jerk, k, out.jerk);
    status.mutable_data()[k] = static_cast<int>(out.status);
  }
  py::dict d;
  d["t"] = t;
  d["com"] = com;
  d["com_vel"] = com_vel;
  d["com_acc"] = com_acc;
  d["euler"] = euler;
  d["resultant_wrench"] = wrench;
  d["contact_wrench"] = contact;
  d["jerk"] = jerk;
  d["status"] = status;
  return d;
}

py::dict solve_wrench(const std::vector<mcpc::contact::Contact>& contacts, const Array& desired,
                      const Array& moment_point, double regularization) {
  mcpc::contact::ContactWrenchSolverParams params;
  params.regularization = regularization;
  mcpc::contact::ContactSet set(static_cast<int>(std::max<std::size_t>(1, contacts.size())));
  for (const auto& c : contacts)
    if (!set.add(c)) throw std::invalid_argument("solve_wrench: two contacts of one limb");
  mcpc::contact::ContactWrenchSolver solver(params);
  const auto& s = solver.solve(set, vec6(desired, "desired"), vec3(moment_point, "moment_point"));
  py::list per_contact;
  for (int i = 0; i < s.num_contacts; ++i) {
    const auto& cw = s.contacts[static_cast<std::size_t>(i)];
    py::dict c;
    c["limb"] = cw.limb;
    c["world"] = from6(cw.world);
    c["local"] = from6(cw.local);
    Array lambda = zeros(cw.num_columns);
    for (int j = 0; j < cw.num_columns; ++j)
      lambda.mutable_data()[j] = s.lambda(cw.first_column + j);
    c["lambda"] = lambda;
    per_contact.append(c);
  }
  py::dict d;
  d["status"] = mcpc::contact::to_string(s.status);
  d["converged"] = s.status == mcpc::contact::WrenchStatus::kConverged;
  d["resultant"] = from6(s.resultant);
  d["residual"] = from6(s.residual);
  d["relative_residual"] = s.relative_residual;
  d["iterations"] = s.iterations;
  d["contacts"] = per_contact;
  return d;
}

template <typename Get>
Array log3(const std::vector<mcpc::sim::ScenarioSample>& log, Get get) {
  Array a = zeros(static_cast<py::ssize_t>(log.size()), 3);
  for (std::size_t i = 0; i < log.size(); ++i)
    put_row(a, static_cast<py::ssize_t>(i), get(log[i]));
  return a;
}

template <typename Get>
Array log6(const std::vector<mcpc::sim::ScenarioSample>& log, Get get) {
  Array a = zeros(static_cast<py::ssize_t>(log.size()), 6);
  for (std::size_t i = 0; i < log.size(); ++i)
    put_row(a, static_cast<py::ssize_t>(i), get(log[i]));
  return a;
}

py::dict scenario(const mcpc::motion::Motion& motion, bool trajectory_only, double push_time,
                  const py::object& push, double extra_time) {
  mcpc::sim::ScenarioOptions o = mcpc::sim::paper_scenario_options(motion);
  o.trajectory_only = trajectory_only;
  o.push_time = push_time;
  if (!push.is_none()) o.push = vec3(push.cast<Array>(), "push");
  o.extra_time = extra_time;
  mcpc::sim::ScenarioResult r;
  {
    py::gil_scoped_release release;
    r = mcpc::sim::run_scenario(motion, o);
  }
  const auto& log = r.log;
  using S = mcpc::sim::ScenarioSample;
  const auto n = static_cast<py::ssize_t>(log.size());
  Array t = zeros(n), margin = zeros(n), total_us = zeros(n);
  py::array_t<unsigned> mask(n);
  py::array_t<int> status(n);
  const auto limbs = static_cast<py::ssize_t>(mcpc::kMaxLimbs);
  Array limb_desired({n, limbs, py::ssize_t{6}}), limb_actual({n, limbs, py::ssize_t{6}});
  for (py::ssize_t i = 0; i < n; ++i) {
    const S& s = log[static_cast<std::size_t>(i)];
    t.mutable_data()[i] = s.t;
    margin.mutable_data()[i] = s.zmp_projected_margin;
    total_us.mutable_data()[i] = s.times.total;
    mask.mutable_data()[i] = s.contact_mask;
    status.mutable_data()[i] = static_cast<int>(s.status);
    for (int l = 0; l < mcpc::kMaxLimbs; ++l) {
      for (int j = 0; j < 6; ++j) {
        limb_desired.mutable_data()[i * 6 * mcpc::kMaxLimbs + 6 * l + j] =
            s.limb_desired[static_cast<std::size_t>(l)](j);
        limb_actual.mutable_data()[i * 6 * mcpc::kMaxLimbs + 6 * l + j] =
            s.limb_actual[static_cast<std::size_t>(l)](j);
      }
    }
  }
  py::dict logs;
  logs["t"] = t;
  logs["com_ref"] = log3(log, [](const S& s) { return s.com_ref; });
  logs["com_planned"] = log3(log, [](const S& s) { return s.com_planned; });
  logs["com_desired"] = log3(log, [](const S& s) { return s.com_desired; });
  logs["com_actual"] = log3(log, [](const S& s) { return s.com_actual; });
  logs["euler_ref"] = log3(log, [](const S& s) { return s.euler_ref; });
  logs["euler_planned"] = log3(log, [](const S& s) { return s.euler_planned; });
  logs["euler_actual"] = log3(log, [](const S& s) { return s.euler_actual; });
  logs["planned_wrench"] = log6(log, [](const S& s) { return s.planned_wrench; });
  logs["projected_wrench"] = log6(log, [](const S& s) { return s.projected_wrench; });
  logs["desired_wrench"] = log6(log, [](const S& s) { return s.desired_wrench; });
  logs["zmp_planned"] = log3(log, [](const S& s) { return s.zmp_planned; });
  logs["zmp_projected"] = log3(log, [](const S& s) { return s.zmp_projected; });
  logs["zmp_desired"] = log3(log, [](const S& s) { return s.zmp_desired; });
  logs["zmp_actual"] = log3(log, [](const S& s) { return s.zmp_actual; });
  logs["zmp_projected_margin"] = margin;
  logs["limb_desired"] = limb_desired;
  logs["limb_actual"] = limb_actual;
  logs["contact_mask"] = mask;
  logs["status"] = status;
  logs["total_us"] = total_us;
  py::dict d;
  d["name"] = r.name;
  d["steps"] = r.steps;
  d["not_ok"] = r.not_ok;
  d["sensor_faults"] = r.sensor_faults;
  d["max_tracking_error"] = r.max_tracking_error;
  d["final_reference_error"] = r.final_reference_error;
  d["max_cone_distance_rel"] = r.max_cone_distance_rel;
  d["min_zmp_projected_margin"] = r.min_zmp_projected_margin;
  d["min_zmp_planned_margin"] = r.min_zmp_planned_margin;
  d["median_total_us"] = r.median_times.total;
  d["log"] = logs;
  return d;
}

#ifdef MCPC_PYTHON_HUMANOID
py::dict humanoid(const mcpc::motion::Motion& motion, double duration, bool sensor_noise,
                  double push_time, const py::object& push, const std::string& model_dir,
                  const std::string& robot, double mass_error, std::uint64_t seed,
                  std::uint64_t terrain_seed, double terrain_height, double terrain_tilt_deg,
                  bool feedback, bool damping) {
  mcpc::sim::HumanoidSimOptions o;
  if (!model_dir.empty()) o.model_dir = model_dir;
  o.robot = robot;
  o.controller = mcpc::sim::humanoid_controller_params(motion);
  // The stabilizer off as mcpc-sim's --no-feedback / --no-damping: eq. (11) without feedback,
  // eq. (15) with K_f = 0 (the displacement stays at zero, p^c = p^d).
  o.controller.controller.feedback_enabled = feedback;
  if (!damping) {
    for (mcpc::DampingLimbParams& l : o.controller.controller.damping.limbs) {
      l.contact.kf.setZero();
      l.non_contact.kf.setZero();
    }
  }
  o.duration = duration;
  o.sensor_noise = sensor_noise;
  o.seed = seed;
  o.mass_error = mass_error;
  o.terrain.seed = terrain_seed;
  o.terrain.height = terrain_height;
  o.terrain.tilt_deg = terrain_tilt_deg;
  o.push_time = push_time;
  if (!push.is_none()) o.push = vec3(push.cast<Array>(), "push");
  mcpc::sim::HumanoidRunResult r;
  {
    py::gil_scoped_release release;
    r = mcpc::sim::run_humanoid(motion, o);
  }
  using S = mcpc::sim::HumanoidSample;
  const auto n = static_cast<py::ssize_t>(r.log.size());
  Array t = zeros(n), tilt = zeros(n);
  Array com_ref = zeros(n, 3), com_desired = zeros(n, 3), com_estimated = zeros(n, 3),
        com_true = zeros(n, 3), zmp_desired = zeros(n, 3), zmp_measured = zeros(n, 3);
  py::array_t<int> status(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const S& s = r.log[static_cast<std::size_t>(i)];
    t.mutable_data()[i] = s.t;
    tilt.mutable_data()[i] = s.tilt_deg;
    put_row(com_ref, i, s.com_ref);
    put_row(com_desired, i, s.com_desired);
    put_row(com_estimated, i, s.com_estimated);
    put_row(com_true, i, s.com_true);
    put_row(zmp_desired, i, s.zmp_desired);
    put_row(zmp_measured, i, s.zmp_measured);
    status.mutable_data()[i] = static_cast<int>(s.status);
  }
  py::dict logs;
  logs["t"] = t;
  logs["tilt_deg"] = tilt;
  logs["com_ref"] = com_ref;
  logs["com_desired"] = com_desired;
  logs["com_estimated"] = com_estimated;
  logs["com_true"] = com_true;
  logs["zmp_desired"] = zmp_desired;
  logs["zmp_measured"] = zmp_measured;
  logs["status"] = status;
  py::dict d;
  d["name"] = r.name;
  d["outcome"] = mcpc::sim::to_string(mcpc::sim::humanoid_outcome(r));
  d["fell"] = r.fell;
  d["fall_reason"] = r.fall_reason;
  d["diverged"] = r.diverged;
  d["diverged_reason"] = r.diverged_reason;
  d["reached_end"] = r.reached_end;
  d["max_tilt_deg"] = r.max_tilt_deg;
  d["final_com_error"] = r.final_com_error;
  d["max_com_error"] = r.max_com_error;
  d["max_estimate_error"] = r.max_estimate_error;
  d["not_ok"] = r.not_ok;
  d["holding"] = r.holding;
  d["sim_time"] = r.sim_time;
  d["log"] = logs;
  return d;
}
#endif

}  // namespace

PYBIND11_MODULE(mcpc, m) {
  m.doc() =
      "mcpc: centroidal preview control and stabilization for humanoid multi-contact motion "
      "(Murooka et al., RA-L 2022). Units: SI (m, s, N, N m, rad); arrays are float64.";
  m.attr("__version__") = mcpc::version();
  m.attr("GRAVITY") = mcpc::kGravity;
  m.attr("LEFT_FOOT") = mcpc::to_index(mcpc::Limb::kLeftFoot);
  m.attr("RIGHT_FOOT") = mcpc::to_index(mcpc::Limb::kRightFoot);
  m.attr("LEFT_HAND") = mcpc::to_index(mcpc::Limb::kLeftHand);
  m.attr("RIGHT_HAND") = mcpc::to_index(mcpc::Limb::kRightHand);
  m.attr("HAS_HUMANOID") =
#ifdef MCPC_PYTHON_HUMANOID
      true;
#else
      false;
#endif

  m.def("plan", &plan, py::arg("reference_com"), py::arg("steps"), py::arg("initial_com"),
        py::arg("reference_euler") = py::none(),
        "Runs the centroidal preview planner (eq. 3-7) from initial_com (3,) at rest for `steps` "
        "control periods (2 ms by default). reference_com (and reference_euler, ZYX [rad]) is "
        "(M, 3), row i the reference at t = i * horizon_dt (5 ms by default); the last row holds "
        "after the end. Keyword arguments set CentroidalPlannerParams fields (mass, inertia, "
        "q_linear_position, ..., horizon_steps, control_dt). Returns a dict of arrays: t (K,), "
        "com, com_vel, com_acc, euler (K, 3), resultant_wrench, contact_wrench, jerk (K, 6), "
        "status (K,) (0 = ok).");

  py::class_<mcpc::contact::Contact>(m, "Contact",
                                     "A contact of the wrench distribution (eq. 8): a polygon "
                                     "with friction pyramids at its vertices.")
      .def_property_readonly("limb", &mcpc::contact::Contact::limb)
      .def_property_readonly("friction", &mcpc::contact::Contact::friction)
      .def_property_readonly("num_vertices", &mcpc::contact::Contact::num_vertices)
      .def_property_readonly("position",
                             [](const mcpc::contact::Contact& c) { return from3(c.position()); })
      .def_property_readonly("rotation", [](const mcpc::contact::Contact& c) {
        Array a = zeros(3, 3);
        for (int r = 0; r < 3; ++r)
          for (int k = 0; k < 3; ++k)
            a.mutable_data()[3 * r + k] = c.rotation()(r, k);
        return a;
      });
  m.def(
      "surface_contact",
      [](int limb, const Array& vertices, double friction, const py::object& rotation,
         const py::object& position, double inner_margin) {
        mcpc::contact::SurfaceContactParams p;
        p.limb = limb;
        p.vertices = rows3(vertices, "vertices");
        p.friction = friction;
        p.inner_margin = inner_margin;
        mcpc::contact::Contact c = mcpc::contact::Contact::surface(p);
        const mcpc::Matrix3d r = rotation.is_none() ? mcpc::Matrix3d::Identity()
                                                    : mat3(rotation.cast<Array>(), "rotation");
        const mcpc::Vector3d o =
            position.is_none() ? mcpc::Vector3d::Zero() : vec3(position.cast<Array>(), "position");
        if (!o.allFinite()) {
          throw std::invalid_argument("surface_contact: position = " + text(o) + " must be finite");
        }
        if (!mcpc::so3::is_rotation(r) || !c.set_pose(r, o)) {
          throw std::invalid_argument("surface_contact: rotation = " + text(r) +
                                      " is not a rotation matrix (orthonormal to 1e-6, "
                                      "determinant +1)");
        }
        return c;
      },
      py::arg("limb"), py::arg("vertices"), py::arg("friction") = 0.6,
      py::arg("rotation") = py::none(), py::arg("position") = py::none(),
      py::arg("inner_margin") = 0.0,
      "A surface contact: polygon vertices (n, 3) in the contact frame (z = 0), friction mu, "
      "posed at rotation (3, 3) contact -> world and position (3,) [m].");
  m.def("solve_wrench", &solve_wrench, py::arg("contacts"), py::arg("desired"),
        py::arg("moment_point"), py::arg("regularization") = 1e-6,
        "ContactWrenchSolver (eq. 9 / 13): the feasible resultant closest to desired (6,) "
        "[f; n about moment_point] over the contacts. Returns status, resultant, residual, "
        "relative_residual and per contact limb, world (6,) [f; n about the contact origin], "
        "local (6,) and lambda [N].");

  py::class_<mcpc::motion::Motion>(m, "Motion", "A loaded motion file (docs/motion.md).")
      .def_readonly("name", &mcpc::motion::Motion::name)
      .def_readonly("description", &mcpc::motion::Motion::description)
      .def_readonly("centroidal_only", &mcpc::motion::Motion::centroidal_only)
      .def_property_readonly(
          "start_time", [](const mcpc::motion::Motion& mo) { return mo.sequence.start_time(); })
      .def_property_readonly("end_time",
                             [](const mcpc::motion::Motion& mo) { return mo.sequence.end_time(); })
      .def(
          "reference_com",
          [](const mcpc::motion::Motion& mo, const Array& times) {
            const mcpc::motion::ReferenceTimeline timeline = mo.make_timeline();
            Array out = zeros(times.size(), 3);
            for (py::ssize_t i = 0; i < times.size(); ++i)
              put_row(out, i, timeline.sample(times.data()[i]).com);
            return out;
          },
          py::arg("times"), "The CoM reference c^ref [m] (K, 3) of the motion at times (K,) [s].");
  m.def("load_motion", &mcpc::motion::load_motion_file, py::arg("path"),
        "Loads a YAML motion file (raises ValueError with file:line: key: message).");
  m.def("load_motion_string", &mcpc::motion::load_motion_string, py::arg("yaml"),
        py::arg("source") = "<string>");
  m.def("run_scenario", &scenario, py::arg("motion"), py::arg("trajectory_only") = false,
        py::arg("push_time") = -1.0, py::arg("push") = py::none(), py::arg("extra_time") = 1.0,
        "Runs the motion through the Controller on the centroidal plant with the paper's options "
        "for it (sim::run_scenario). Returns the summary and 'log', a dict of arrays, one row per "
        "2 ms cycle: t, com_ref/planned/desired/actual, euler_*, *_wrench (6), zmp_*, "
        "limb_desired/limb_actual (K, 8, 6) in the limb-end frames, contact_mask, status.");
#ifdef MCPC_PYTHON_HUMANOID
  m.def("run_humanoid", &humanoid, py::arg("motion"), py::arg("duration") = -1.0,
        py::arg("sensor_noise") = false, py::arg("push_time") = -1.0, py::arg("push") = py::none(),
        py::arg("model_dir") = "", py::arg("robot") = "", py::arg("mass_error") = 0.0,
        py::arg("seed") = 1, py::arg("terrain_seed") = 0, py::arg("terrain_height") = 0.0,
        py::arg("terrain_tilt_deg") = 0.0, py::arg("feedback") = true, py::arg("damping") = true,
        "Runs the motion full body on the humanoid in MuJoCo (sim::run_humanoid): the controller "
        "sees only encoders, F/T and IMU. robot: a robot description file (docs/robots.md; empty: "
        "the mcpc humanoid); mass_error: the controller plans with (1 + mass_error) m; seed: the "
        "sensor noise's; terrain_*: uneven floor (HumanoidSimOptions::terrain); feedback / damping "
        "false: the stabilizer's eq. (11) feedback / eq. (15) damping off, as mcpc-sim's "
        "--no-feedback / --no-damping. Invalid options raise ValueError naming the field. Returns "
        "the summary (fell, max_com_error, ...) and 'log' with the ground truth for evaluation.");
#endif
  py::register_exception<mcpc::motion::MotionFileError>(m, "MotionFileError", PyExc_ValueError);
}
