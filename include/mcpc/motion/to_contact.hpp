// A motion contact (motion::ContactSpec) as the wrench-distribution contact of the contact layer.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include "mcpc/contact/contact.hpp"
#include "mcpc/motion/contact_spec.hpp"

namespace mcpc::sim {

/// The wrench-distribution contact of a motion contact (vertices, margin, mu; `ridges` pyramid
/// edges per vertex), posed at the spec's nominal pose. Throws std::invalid_argument.
contact::Contact to_contact(const motion::ContactSpec& spec, int limb, int ridges = 4);

}  // namespace mcpc::sim

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/motion/detail/to_contact_impl.hpp"
#endif
