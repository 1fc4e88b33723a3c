// A loaded motion turned, moved and retimed, as scripts/transform_motion.py writes it as a file
// (the full-body invariance and replay tests).
#pragma once

#include "mcpc/math/so3.hpp"
#include "mcpc/motion/motion_file.hpp"

namespace mcpc::test {

// The motion turned by `yaw` about the world z axis through the origin, then moved by `move`,
// with every time multiplied by `retime`: what scripts/transform_motion.py writes as a file,
// done on the loaded motion. Contact frames (poses, moving amplitudes, which are world vectors),
// swing offsets (world vectors), the ladder rule's centre and direction and the Euler keyframes'
// yaw turn with the scene; vertices and grasp points are in the contact frames and stay.
inline motion::Motion transformed(const motion::Motion& m, double yaw, const Vector3d& move,
                                  double retime = 1.0) {
  const Matrix3d r = so3::exp(Vector3d(0.0, 0.0, yaw));
  motion::Motion out;
  out.name = m.name;
  out.description = m.description;
  out.centroidal_only = m.centroidal_only;
  out.controller = m.controller;
  out.reference = m.reference;
  const Vector3d c(m.reference.ladder_centre.x(), m.reference.ladder_centre.y(), 0.0);
  const Vector3d f(m.reference.ladder_forward.x(), m.reference.ladder_forward.y(), 0.0);
  out.reference.ladder_centre = (r * c + move).head<2>();
  out.reference.ladder_forward = (r * f).head<2>();
  for (motion::EulerKeyframe& k : out.reference.euler_keyframes) {
    k.time *= retime;
    k.euler.z() += yaw;
  }
  for (int l = 0; l < kMaxLimbs; ++l) {
    for (const motion::LimbPhase& ph : m.sequence.phases(l)) {
      if (ph.kind == motion::PhaseKind::kContact) {
        motion::ContactSpec s = ph.contact;
        s.pose.position = r * s.pose.position + move;
        s.pose.rotation = r * s.pose.rotation;
        s.motion.translation_amplitude = r * s.motion.translation_amplitude;
        s.motion.rotation_amplitude = r * s.motion.rotation_amplitude;
        s.motion.period *= retime;
        out.sequence.add_contact_phase(l, retime * ph.start, retime * ph.end, s);
      } else {
        motion::SwingParams s = ph.swing;
        s.mid_offset = r * s.mid_offset;
        out.sequence.add_swing_phase(l, retime * ph.start, retime * ph.end, s);
      }
    }
  }
  out.sequence.finalize();
  out.reference.validate();
  return out;
}

}  // namespace mcpc::test
