// The parameter checks of every Params / Options struct, with one message format:
//
//   "<Params>.<field> = <value>: must be <rule> [<unit>]"
//
// e.g. "WholeBodyControllerParams.foothold_time_constant = 0: must be finite and > 0 [s]". The
// unit and its brackets are left out for a dimensionless value. The value is printed with the
// fewest digits that read back to the same double (nan and inf as such), so a message can be
// pasted back into a config file. An element of a vector is named "<field>[<index>]".
//
// A check is an inline comparison; only its failure calls the cold, never-inlined thrower, which
// builds the message. So a check allocates nothing unless it throws, and a validate() that calls
// only these is as cheap as its comparisons. Header-only: no library, no dependency.
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "mcpc/config/inline.hpp"

namespace mcpc::param {

/// The shortest decimal text of v that reads back to v ("0.1", "1e-06", "1e+12", "nan", "-inf";
/// std::to_chars's shortest form).
MCPC_COLD MCPC_NOINLINE inline std::string format_value(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0.0 ? "inf" : "-inf";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round trip
  return std::string(buf, r.ptr);
}

/// The decimal text of an integer.
MCPC_COLD MCPC_NOINLINE inline std::string format_value(long long v) { return std::to_string(v); }

namespace detail {

// "<owner>.<field>[<index>] = <value>: must be <rule> [<unit>]"; index < 0: no index, unit null
// or empty: no unit.
MCPC_COLD MCPC_NOINLINE inline std::string message(const char* owner, const char* field,
                                                   long long index, const std::string& value,
                                                   const std::string& rule, const char* unit) {
  std::string m = std::string(owner) + "." + field;
  if (index >= 0) m += "[" + std::to_string(index) + "]";
  m += " = " + value + ": must be " + rule;
  if (unit != nullptr && *unit != '\0') m += std::string(" [") + unit + "]";
  return m;
}

// The rule of an interval check: "in (0, 1]" with the bounds printed as the values are.
MCPC_COLD MCPC_NOINLINE inline std::string interval(const char* open, double lo, double hi,
                                                    const char* close) {
  return std::string("in ") + open + format_value(lo) + ", " + format_value(hi) + close;
}

MCPC_COLD MCPC_NOINLINE inline std::string interval(const char* open, long long lo, long long hi,
                                                    const char* close) {
  return std::string("in ") + open + format_value(lo) + ", " + format_value(hi) + close;
}

}  // namespace detail

/// The message "<owner>.<field> = <value>: must be <rule> [<unit>]" with `value` printed as
/// given, for a caller that throws its own subclass of std::invalid_argument.
MCPC_COLD MCPC_NOINLINE inline std::string message(const char* owner, const std::string& field,
                                                   const std::string& value,
                                                   const std::string& rule,
                                                   const char* unit = nullptr) {
  return detail::message(owner, field.c_str(), -1, value, rule, unit);
}

/// Throws std::invalid_argument("<owner>.<field> = <value>: must be <rule> [<unit>]").
[[noreturn]] MCPC_COLD MCPC_NOINLINE inline void fail(const char* owner, const char* field,
                                                      double value, const std::string& rule,
                                                      const char* unit = nullptr) {
  throw std::invalid_argument(detail::message(owner, field, -1, format_value(value), rule, unit));
}

/// As fail(), for an integer value.
[[noreturn]] MCPC_COLD MCPC_NOINLINE inline void fail_int(const char* owner, const char* field,
                                                          long long value, const std::string& rule,
                                                          const char* unit = nullptr) {
  throw std::invalid_argument(detail::message(owner, field, -1, format_value(value), rule, unit));
}

/// As fail(), for element `index` of a vector field: "<owner>.<field>[<index>] = ...".
[[noreturn]] MCPC_COLD MCPC_NOINLINE inline void fail_at(const char* owner, const char* field,
                                                         long long index, double value,
                                                         const std::string& rule,
                                                         const char* unit = nullptr) {
  throw std::invalid_argument(
      detail::message(owner, field, index, format_value(value), rule, unit));
}

/// As fail(), for a value that is not one number (a matrix, a name): `value` is printed as given.
[[noreturn]] MCPC_COLD MCPC_NOINLINE inline void fail_text(const char* owner, const char* field,
                                                           const std::string& value,
                                                           const std::string& rule,
                                                           const char* unit = nullptr) {
  throw std::invalid_argument(detail::message(owner, field, -1, value, rule, unit));
}

/// As fail_text(), for element `index` of a vector field: "<owner>.<field>[<index>] = ...".
[[noreturn]] MCPC_COLD MCPC_NOINLINE inline void fail_text_at(const char* owner, const char* field,
                                                              long long index,
                                                              const std::string& value,
                                                              const std::string& rule,
                                                              const char* unit = nullptr) {
  throw std::invalid_argument(detail::message(owner, field, index, value, rule, unit));
}

/// Throws fail(owner, field, value, rule, unit) unless ok. `rule` is a literal: a rule with
/// numbers in it is one of the checks below, which build it only when they throw.
inline void require(bool ok, const char* owner, const char* field, double value, const char* rule,
                    const char* unit = nullptr) {
  if (!ok) fail(owner, field, value, rule, unit);
}

/// As require(), for an integer value.
inline void require_int(bool ok, const char* owner, const char* field, long long value,
                        const char* rule, const char* unit = nullptr) {
  if (!ok) fail_int(owner, field, value, rule, unit);
}

/// v is finite ("must be finite").
inline void finite(const char* owner, const char* field, double v, const char* unit = nullptr) {
  if (!std::isfinite(v)) fail(owner, field, v, "finite", unit);
}

/// v is finite and > 0.
inline void positive(const char* owner, const char* field, double v, const char* unit = nullptr) {
  if (!(v > 0.0) || !std::isfinite(v)) fail(owner, field, v, "finite and > 0", unit);
}

/// v is finite and >= 0.
inline void non_negative(const char* owner, const char* field, double v,
                         const char* unit = nullptr) {
  if (!(v >= 0.0) || !std::isfinite(v)) fail(owner, field, v, "finite and >= 0", unit);
}

/// v > 0, infinity allowed (a limit that infinity turns off); NaN fails.
inline void above_zero(const char* owner, const char* field, double v, const char* unit = nullptr) {
  if (!(v > 0.0)) fail(owner, field, v, "> 0", unit);
}

/// v >= 0, infinity allowed (a limit that infinity turns off); NaN fails.
inline void at_least_zero(const char* owner, const char* field, double v,
                          const char* unit = nullptr) {
  if (!(v >= 0.0)) fail(owner, field, v, ">= 0", unit);
}

/// v in [lo, hi] (NaN fails).
inline void in_closed(const char* owner, const char* field, double v, double lo, double hi,
                      const char* unit = nullptr) {
  if (!(v >= lo && v <= hi)) fail(owner, field, v, detail::interval("[", lo, hi, "]"), unit);
}

/// v in (lo, hi) (NaN fails).
inline void in_open(const char* owner, const char* field, double v, double lo, double hi,
                    const char* unit = nullptr) {
  if (!(v > lo && v < hi)) fail(owner, field, v, detail::interval("(", lo, hi, ")"), unit);
}

/// v in (lo, hi] (NaN fails).
inline void in_open_closed(const char* owner, const char* field, double v, double lo, double hi,
                           const char* unit = nullptr) {
  if (!(v > lo && v <= hi)) fail(owner, field, v, detail::interval("(", lo, hi, "]"), unit);
}

/// v in [lo, hi) (NaN fails).
inline void in_closed_open(const char* owner, const char* field, double v, double lo, double hi,
                           const char* unit = nullptr) {
  if (!(v >= lo && v < hi)) fail(owner, field, v, detail::interval("[", lo, hi, ")"), unit);
}

/// Integer v in [lo, hi].
inline void int_in(const char* owner, const char* field, long long v, long long lo, long long hi) {
  if (v < lo || v > hi) fail_int(owner, field, v, detail::interval("[", lo, hi, "]"));
}

/// Integer v >= lo.
inline void int_at_least(const char* owner, const char* field, long long v, long long lo) {
  if (v < lo) fail_int(owner, field, v, ">= " + format_value(lo));
}

/// Every element of v (an Eigen vector, std::array, ...) is finite; the first that is not is
/// named "<field>[<index>]".
template <typename Vector>
void all_finite(const char* owner, const char* field, const Vector& v, const char* unit = nullptr) {
  for (long long i = 0; i < static_cast<long long>(v.size()); ++i) {
    const double x = v[static_cast<std::size_t>(i)];
    if (!std::isfinite(x)) fail_at(owner, field, i, x, "finite", unit);
  }
}

/// Every element of v is finite and >= 0.
template <typename Vector>
void all_non_negative(const char* owner, const char* field, const Vector& v,
                      const char* unit = nullptr) {
  for (long long i = 0; i < static_cast<long long>(v.size()); ++i) {
    const double x = v[static_cast<std::size_t>(i)];
    if (!(x >= 0.0) || !std::isfinite(x)) fail_at(owner, field, i, x, "finite and >= 0", unit);
  }
}

/// Every element of v is finite and > 0.
template <typename Vector>
void all_positive(const char* owner, const char* field, const Vector& v,
                  const char* unit = nullptr) {
  for (long long i = 0; i < static_cast<long long>(v.size()); ++i) {
    const double x = v[static_cast<std::size_t>(i)];
    if (!(x > 0.0) || !std::isfinite(x)) fail_at(owner, field, i, x, "finite and > 0", unit);
  }
}

}  // namespace mcpc::param
