// Motion files: a contact sequence and its reference rules described in YAML (format and units:
// docs/motion.md). Parsing lives in src/io/motion_file.cpp; yaml-cpp is not exposed.
#pragma once

#include "mcpc/config/abi.hpp"

#include <cstddef>
#include <stdexcept>
#include <string>

#include "mcpc/motion/motion.hpp"

namespace mcpc::motion {

/// Largest motion file accepted [bytes]. The paper's motions are 1-3 KB; 1 MiB holds some 10 000
/// phases. yaml-cpp needs about 230 bytes of memory per byte of input (a 40 MB file took 9.3 GB
/// and 62 s before its first error), so the bound keeps a parse below ~250 MB, and files are
/// read only this far (/dev/zero used to be read until std::bad_alloc).
inline constexpr std::size_t kMaxMotionFileBytes = 1u << 20;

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

/// Loads a motion file. Throws MotionFileError (line and key) on any error, including an
/// unreadable file or one larger than kMaxMotionFileBytes (line 0), a repeated key, and a
/// non-integer where an integer is meant.
Motion load_motion_file(const std::string& path);
/// Same from YAML text; `source` names it in error messages.
Motion load_motion_string(const std::string& yaml, const std::string& source = "<string>");

}  // namespace mcpc::motion
