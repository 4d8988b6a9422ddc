// FromString for the enums that have a ToString overload (the options'
// enum values, see options.h): one lookup by name instead of a chain of
// comparisons per enum.
#pragma once

#include <initializer_list>
#include <string>

namespace dpba {

// Sets *value to the one of `values` whose ToString is `name`; false when
// none is.
template <class Enum>
bool EnumFromName(const std::string& name, std::initializer_list<Enum> values,
                  Enum* value) {
  for (Enum candidate : values) {
    if (ToString(candidate) == name) {
      *value = candidate;
      return true;
    }
  }
  return false;
}

}  // namespace dpba
