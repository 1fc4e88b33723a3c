#pragma once
#include "mcpc/contact/contact_set.hpp"

#include <stdexcept>
#include <string>

namespace mcpc::contact {

MCPC_INLINE ContactSet::ContactSet(int capacity) {
  if (capacity < 1 || capacity > kMaxContacts) {
    throw std::invalid_argument("ContactSet capacity is invalid: " + std::to_string(capacity) +
                                " (must be in [1, " + std::to_string(kMaxContacts) + "])");
  }
  slots_.resize(static_cast<std::size_t>(capacity));
}

MCPC_INLINE bool ContactSet::add(const Contact& contact) noexcept {
  if (size_ >= capacity() || find(contact.limb()) != nullptr) return false;
  slots_[static_cast<std::size_t>(size_++)] = contact;
  return true;
}

MCPC_INLINE bool ContactSet::set(const Contact& contact) noexcept {
  if (Contact* c = find(contact.limb())) {
    *c = contact;
    return true;
  }
  return add(contact);
}

MCPC_INLINE bool ContactSet::remove(LimbId limb) noexcept {
  for (int i = 0; i < size_; ++i) {
    if (slots_[static_cast<std::size_t>(i)].limb() != limb) continue;
    for (int k = i; k + 1 < size_; ++k) {
      slots_[static_cast<std::size_t>(k)] = slots_[static_cast<std::size_t>(k + 1)];
    }
    --size_;
    return true;
  }
  return false;
}

MCPC_INLINE bool ContactSet::set_pose(LimbId limb, const Matrix3d& rotation,
                                      const Vector3d& position) noexcept {
  Contact* c = find(limb);
  return c != nullptr && c->set_pose(rotation, position);
}

MCPC_INLINE bool ContactSet::set_weight(LimbId limb, double w) noexcept {
  Contact* c = find(limb);
  return c != nullptr && c->set_weight(w);
}

MCPC_INLINE const Contact* ContactSet::find(LimbId limb) const noexcept {
  for (int i = 0; i < size_; ++i) {
    if (slots_[static_cast<std::size_t>(i)].limb() == limb) {
      return &slots_[static_cast<std::size_t>(i)];
    }
  }
  return nullptr;
}

MCPC_INLINE Contact* ContactSet::find(LimbId limb) noexcept {
  const ContactSet* self = this;
  return const_cast<Contact*>(self->find(limb));
}

MCPC_INLINE int ContactSet::num_generators() const noexcept {
  int n = 0;
  for (int i = 0; i < size_; ++i)
    n += slots_[static_cast<std::size_t>(i)].num_generators();
  return n;
}

}  // namespace mcpc::contact
