#pragma once
#include "mcpc/motion/to_contact.hpp"

#include <cstddef>

namespace mcpc::sim {

MCPC_INLINE contact::Contact to_contact(const motion::ContactSpec& spec, int limb, int ridges) {
  contact::Contact c;
  if (spec.kind == motion::ContactKind::kSurface) {
    contact::SurfaceContactParams p;
    p.limb = limb;
    for (int i = 0; i < spec.num_vertices; ++i) {
      p.vertices.push_back(spec.vertex_frames[static_cast<std::size_t>(i)].position);
    }
    p.friction = spec.friction;
    p.ridges = ridges;
    p.inner_margin = spec.inner_margin;
    c = contact::Contact::surface(p);
  } else {
    contact::GraspContactParams p;
    p.limb = limb;
    for (int i = 0; i < spec.num_vertices; ++i) {
      const auto& f = spec.vertex_frames[static_cast<std::size_t>(i)];
      contact::GraspVertex v;
      v.position = f.position;
      v.rotation = f.rotation;
      p.vertices.push_back(v);
    }
    p.friction = spec.friction;
    p.ridges = ridges;
    c = contact::Contact::grasp(p);
  }
  c.set_pose(spec.pose.rotation, spec.pose.position);
  return c;
}

}  // namespace mcpc::sim
