// The registry side of lists.h: pybind11's wrappers found by their values' addresses and moved.
#include "lists.h"

#include <cstdint>
#include <stdexcept>

namespace groundcal::python {

std::vector<Held> HeldIn(const void* begin, std::size_t bytes) {
  std::vector<Held> held;
  const auto low = reinterpret_cast<std::uintptr_t>(begin);
  const auto high = low + bytes;
  for (const auto& [value, instance] : py::detail::get_internals().registered_instances) {
    const auto at = reinterpret_cast<std::uintptr_t>(value);
    if (at < low || at >= high) continue;
    for (const auto& v_h : py::detail::values_and_holders(instance)) {
      // Inside the range whole: not the object that encloses it (a struct's first member has
      // the struct's address).
      if (v_h.value_ptr() == value && at + v_h.type->type_size <= high) {
        held.push_back({instance, v_h.type, static_cast<const char*>(value)});
      }
    }
  }
  return held;
}

void Repoint(const std::vector<Held>& held, const std::vector<char*>& to) {
  for (const Held& h : held) {
    if (!py::detail::deregister_instance(h.instance, const_cast<char*>(h.value), h.type)) {
      throw std::logic_error("groundcal: a list element's wrapper was not registered");
    }
  }
  for (std::size_t i = 0; i < held.size(); ++i) {
    auto v_h = held[i].instance->get_value_and_holder(held[i].type);
    v_h.value_ptr() = to[i];
    py::detail::register_instance(held[i].instance, to[i], held[i].type);
  }
}

std::size_t ListIndex(std::ptrdiff_t i, std::size_t n) {
  const auto size = static_cast<std::ptrdiff_t>(n);
  if (i < 0) i += size;
  if (i < 0 || i >= size) throw py::index_error("list index out of range");
  return static_cast<std::size_t>(i);
}

}  // namespace groundcal::python
