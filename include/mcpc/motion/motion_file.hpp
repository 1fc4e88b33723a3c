// Motion files: a contact sequence and its reference rules described in YAML (format and units:
// docs/motion.md). Parsing lives in src/motion/motion_file.cpp; yaml-cpp is not exposed.
#pragma once

#include "mcpc/abi.hpp"

#include <stdexcept>
#include <string>

#include "mcpc/motion/contact_sequence.hpp"
#include "mcpc/motion/reference_rules.hpp"

namespace mcpc::motion {

/// A malformed or physically inconsistent motion file. what() reads
/// "<source>:<line>: <key>: <message>"; line is 1-based (0 when unknown).
class MotionFileError : public std::runtime_error {
 public:
  MotionFileError(const std::string& what, int line, const std::string& key)
      : std::runtime_error(what), line_(line), key_(key) {}
  int line() const noexcept { return line_; }
  const std::string& key() const noexcept { return key_; }

 private:
  int line_;
  std::string key_;
};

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

/// Loads a motion file. Throws MotionFileError (line and key) on any error, including an
/// unreadable file (line 0).
Motion load_motion_file(const std::string& path);
/// Same from YAML text; `source` names it in error messages.
Motion load_motion_string(const std::string& yaml, const std::string& source = "<string>");

}  // namespace mcpc::motion
