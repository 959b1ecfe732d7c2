// Helpers for the Check() method every stage's options struct has.
//
// The message follows one template that names the struct, the field, the
// value and the rule, for example:
//   Invalid configuration. CalibOptions::max_rms_px = -1. Violated
//   constraint: max_rms_px > 0
#pragma once

#include <sstream>
#include <string>

namespace stereocell {

// Builds the message above; returns false so Check() can `return` it.
template <typename T>
bool ViolatedConstraint(std::string* error,
                        const char* struct_name,
                        const char* field,
                        const T& value,
                        const std::string& rule) {
  if (error != nullptr) {
    std::ostringstream s;
    s << "Invalid configuration. " << struct_name << "::" << field << " = "
      << value << ". Violated constraint: " << rule;
    *error = s.str();
  }
  return false;
}

// Calls options.Check() and throws InvalidConfiguration with its message.
template <typename Options>
void CheckOptionsOrThrow(const Options& options);

}  // namespace stereocell

// Implementation

#include "stereocell/core/error.h"

namespace stereocell {

template <typename Options>
void CheckOptionsOrThrow(const Options& options) {
  std::string error;
  if (!options.Check(&error)) {
    throw InvalidConfiguration(error);
  }
}

}  // namespace stereocell
