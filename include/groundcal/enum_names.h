// One table-driven name <-> value mapping for the enums of the options (situation, loss, model,
// ...), so that every flag and file field that takes a name parses and words its error alike.
//
//   constexpr EnumName<LossType> kLossNames[] = {{LossType::kTrivial, "trivial"}, ...};
//   const char* LossTypeName(LossType l) { return NameOf(kLossNames, l); }
//   LossType ParseLossType(const std::string& s) { return ParseName(kLossNames, s, "loss"); }
//
// A table may list a value twice (an alias such as "soft-l1"): the first entry is its name.
#pragma once

#include <cstddef>
#include <string>

#include "groundcal/error.h"

namespace groundcal {

template <typename E>
struct EnumName {
  E value;
  const char* name;
};

template <typename E, std::size_t N>
const char* NameOf(const EnumName<E> (&table)[N], E value) {
  for (const EnumName<E>& entry : table) {
    if (entry.value == value) return entry.name;
  }
  return "?";
}

// The names of a table, once each value, as "a, b, c" (aliases left out).
template <typename E, std::size_t N>
std::string NameList(const EnumName<E> (&table)[N]) {
  std::string list;
  for (std::size_t k = 0; k < N; ++k) {
    bool alias = false;
    for (std::size_t j = 0; j < k; ++j) alias = alias || table[j].value == table[k].value;
    if (alias) continue;
    if (!list.empty()) list += ", ";
    list += table[k].name;
  }
  return list;
}

// The value of `name`; throws InputError "WHAT: 'NAME' is not one of a, b, c" otherwise.
template <typename E, std::size_t N>
E ParseName(const EnumName<E> (&table)[N], const std::string& name, const char* what) {
  for (const EnumName<E>& entry : table) {
    if (name == entry.name) return entry.value;
  }
  throw InputError(std::string(what) + ": '" + name + "' is not one of " + NameList(table));
}

}  // namespace groundcal
