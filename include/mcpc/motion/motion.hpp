// A motion: a finalized contact sequence and its reference rules, as a motion file describes it
// (motion/motion_file.hpp loads one) or as code builds it.
#pragma once

#include "mcpc/config/abi.hpp"

#include <string>

#include "mcpc/motion/contact_sequence.hpp"
#include "mcpc/motion/reference_rules.hpp"

namespace mcpc::motion {

/// A loaded motion: the finalized contact sequence and the reference rule parameters.
struct Motion {
  std::string name;
  std::string description;
  ContactSequence sequence;       ///< finalized
  ReferenceRuleParams reference;  ///< validated
  /// True when only centroidal trajectory generation is meant (the cartwheel, Fig. 8).
  bool centroidal_only = false;
  /// Builds the reference timeline of this motion (allocates).
  ReferenceTimeline make_timeline() const { return ReferenceTimeline(sequence, reference); }
};

}  // namespace mcpc::motion
