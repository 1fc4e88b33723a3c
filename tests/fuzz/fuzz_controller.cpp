// libFuzzer target: Controller::update (include/mcpc/control/detail/controller_impl.hpp) with
// random contact sets (surface and grasp contacts: single vertex, collinear, mu from 0 to large,
// poses near and far), wrench readings, actual states, limb targets and references, over a few
// cycles with contacts switching between cycles. One controller (default parameters) is reset for
// every input. Contract (controller.hpp): update() is noexcept and allocation-free, holds
// everything on invalid input, and its output is meaningful when the status is kOk. Checked:
//   * no crash, hang, leak or undefined behaviour (the sanitizers);
//   * kInvalidInput advances nothing (time unchanged);
//   * for "sane" inputs (finite, bounded, rotations orthonormal) a kOk output is finite.
// A violation aborts (a finding).
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <vector>

#include "fuzz_input.hpp"
#include "mcpc/control/controller.hpp"
#include "mcpc/math/so3.hpp"

namespace {

using mcpc::Matrix3d;
using mcpc::Vector3d;
using mcpc::Vector6d;
namespace contact = mcpc::contact;

class FuzzReference final : public mcpc::CentroidalReferenceSource {
 public:
  mcpc::CentroidalReference value;
  mcpc::CentroidalReference reference(double) const noexcept override { return value; }
};

struct Decoder {
  mcpc::fuzz::FuzzInput& in;
  bool sane = true;  // every value so far finite, bounded and every rotation orthonormal

  double value(double lo, double hi) {
    if (in.integer(0, 15) != 0) return in.real(lo, hi);
    sane = false;
    return in.adversarial(hi);
  }
  Vector3d vec(double half) {
    return Vector3d(value(-half, half), value(-half, half), value(-half, half));
  }
  Matrix3d rotation(double max_angle) {
    if (in.integer(0, 15) != 0)
      return mcpc::so3::exp(Vector3d(in.real(-1, 1), in.real(-1, 1), in.real(-1, 1)) * max_angle);
    sane = false;
    Matrix3d m;
    for (int i = 0; i < 9; ++i)
      m(i) = in.adversarial(2.0);
    return m;
  }
};

bool finite_output(const mcpc::ControllerOutput& o) {
  bool ok = o.desired.com.allFinite() && o.desired.com_velocity.allFinite() &&
            o.desired.rotation.allFinite() && o.desired.angular_velocity.allFinite() &&
            o.desired_wrench.allFinite() && o.distributed_wrench.allFinite() &&
            o.projected_wrench.allFinite() && std::isfinite(o.time);
  for (const auto& l : o.limbs) {
    ok = ok && l.desired_wrench_world.allFinite() && l.compliance_position.allFinite() &&
         l.compliance_rotation.allFinite();
  }
  return ok;
}

std::vector<contact::Contact> decode_contacts(Decoder& d, const Vector3d& base) {
  std::vector<contact::Contact> out;
  const int count = d.in.integer(0, 4);
  for (int limb = 0; limb < count; ++limb) {
    const bool grasp = d.in.integer(0, 3) == 0;
    const int nv = d.in.integer(1, 6);
    const int shape = d.in.integer(0, 2);  // 0 polygon-ish, 1 collinear, 2 single point repeated
    const double mu = d.in.flag() ? d.in.real(0.0, 1.5) : d.value(0.0, 1e4);
    const int ridges = d.in.integer(3, 8);
    const Matrix3d rot = d.rotation(0.6);
    const Vector3d pos = base + d.vec(0.4);
    try {
      contact::Contact c;
      if (grasp) {
        contact::GraspContactParams p;
        p.limb = limb;
        p.friction = mu;
        p.ridges = ridges;
        for (int v = 0; v < nv; ++v) {
          contact::GraspVertex gv;
          gv.position = shape == 2 ? Vector3d::Zero() : d.vec(0.05);
          gv.rotation = d.rotation(3.2);
          p.vertices.push_back(gv);
        }
        c = contact::Contact::grasp(p);
      } else {
        contact::SurfaceContactParams p;
        p.limb = limb;
        p.friction = mu;
        p.ridges = ridges;
        for (int v = 0; v < nv; ++v) {
          const double t = d.value(-0.15, 0.15);
          p.vertices.push_back(shape == 1   ? Vector3d(t, 0.0, 0.0)
                               : shape == 2 ? Vector3d::Zero()
                                            : Vector3d(t, d.value(-0.1, 0.1), 0.0));
        }
        c = contact::Contact::surface(p);
      }
      c.set_pose(rot, pos);
      out.push_back(c);
    } catch (const std::exception&) {
      // Rejected parameters (documented): no contact for this limb.
    }
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static mcpc::Controller controller;
  static contact::ContactSet set(8);
  mcpc::fuzz::FuzzInput in(data, size);
  Decoder d{in};
  const double far = d.in.flag() ? 0.0 : std::pow(10.0, d.in.real(0.0, 5.0));
  const Vector3d base = Vector3d(far, -far, 0.0) + d.vec(0.5);
  std::vector<contact::Contact> contacts = decode_contacts(d, base);
  set.clear();
  for (const auto& c : contacts)
    set.add(c);

  mcpc::CentroidalState initial = mcpc::CentroidalState::from_euler(
      base + Vector3d(0.0, 0.0, 0.9) + d.vec(0.05), d.vec(0.1), d.vec(0.1), d.vec(0.1));
  controller.reset(initial, d.value(0.0, 10.0));
  FuzzReference ref;
  ref.value.com = initial.com + d.vec(0.05);
  ref.value.euler = d.vec(0.1);
  ref.value.wrench << d.vec(50.0), d.vec(10.0);

  mcpc::ControllerInput input;
  input.contacts = &set;
  input.actual = initial;
  const int cycles = d.in.integer(1, 24);
  for (int k = 0; k < cycles; ++k) {
    // Perturb the measured state, the limb targets and readings; sometimes switch contacts.
    input.actual = mcpc::CentroidalState::from_euler(initial.com + d.vec(0.02), d.vec(0.2),
                                                     d.vec(0.05), d.vec(0.2));
    if (d.in.integer(0, 15) == 0) input.actual.rotation = d.rotation(0.1);
    for (int l = 0; l < mcpc::kNumStandardLimbs; ++l) {
      auto& li = input.limbs[static_cast<std::size_t>(l)];
      const contact::Contact* c = set.find(l);
      li.desired_position = (c ? c->position() : base) + d.vec(0.01);
      li.desired_rotation = c && d.in.flag() ? c->rotation() : d.rotation(0.1);
      li.measured_wrench << d.vec(300.0), d.vec(30.0);
    }
    if (d.in.integer(0, 7) == 0 && !contacts.empty()) {
      const int l = d.in.integer(0, static_cast<int>(contacts.size()) - 1);
      if (!set.remove(l)) set.add(contacts[static_cast<std::size_t>(l)]);
    }
    if (d.in.integer(0, 15) == 0) ref.value.com = initial.com + d.vec(0.3);
    const double t_before = controller.output().time;
    const mcpc::ControllerOutput& out = controller.update(input, ref);
    if (out.status == mcpc::ControllerStatus::kInvalidInput && k > 0 && out.time != t_before) {
      std::fprintf(stderr, "controller: kInvalidInput advanced time %.17g -> %.17g\n", t_before,
                   out.time);
      std::abort();
    }
    if (d.sane && out.status == mcpc::ControllerStatus::kOk && !finite_output(out)) {
      std::fprintf(stderr, "controller: kOk with a non-finite output on sane input (cycle %d)\n",
                   k);
      std::abort();
    }
  }
  return 0;
}
