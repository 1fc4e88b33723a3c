// The current contact state C^d: a fixed-capacity set of contacts, at most one per limb.
// Adding, removing and re-posing contacts between control cycles allocates nothing.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <vector>

#include "mcpc/contact/contact.hpp"

namespace mcpc::contact {

/// Largest number of contacts a ContactSet holds and a wrench solver (ContactWrenchSolverParams::
/// max_contacts) accepts: 8 times the limb slots (kMaxLimbs), for applications that add contact
/// points of their own. Without a bound, max_contacts = INT_MAX or max_generators = 1e8 allocated
/// past 6 GB before failing, and 4e8 contacts with a local penalty overflowed the row count.
inline constexpr int kMaxContacts = 64;

class ContactSet {
 public:
  /// Throws std::invalid_argument if capacity is outside [1, kMaxContacts].
  explicit ContactSet(int capacity = 8);

  /// Copies the contact in (no allocation). False if the set is full or the limb is present.
  bool add(const Contact& contact) noexcept;
  /// Replaces the contact of the same limb, or adds it. False only if full.
  bool set(const Contact& contact) noexcept;
  /// Removes the contact of `limb`; false if there is none. Keeps the order of the others.
  bool remove(LimbId limb) noexcept;
  /// Re-poses the contact of `limb` (world rotation contact -> world, origin [m]).
  bool set_pose(LimbId limb, const Matrix3d& rotation, const Vector3d& position) noexcept;
  /// Contact::set_weight of the contact of `limb`; false if there is none or w is out of range.
  bool set_weight(LimbId limb, double w) noexcept;
  void clear() noexcept { size_ = 0; }

  /// Contact of `limb`, or nullptr.
  const Contact* find(LimbId limb) const noexcept;
  Contact* find(LimbId limb) noexcept;

  int size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  int capacity() const noexcept { return static_cast<int>(slots_.size()); }
  const Contact& operator[](int i) const noexcept { return slots_[static_cast<std::size_t>(i)]; }
  Contact& operator[](int i) noexcept { return slots_[static_cast<std::size_t>(i)]; }
  /// Total number of generator columns (columns of G).
  int num_generators() const noexcept;

 private:
  std::vector<Contact> slots_;
  int size_ = 0;
};

}  // namespace mcpc::contact

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/contact/detail/contact_set_impl.hpp"
#endif
