// Error types shown to the user (docs/design.md "Errors").
#pragma once

#include <stdexcept>
#include <string>

namespace dpba {

// Bad input at a boundary: a file, a config key, a message. The text names
// the file, the line and the field where they are known.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

// Builds "file:line: field 'name': message" (line and field are optional:
// line <= 0 or an empty field leaves them out).
std::string FormatInputError(const std::string& file, int line,
                             const std::string& field,
                             const std::string& message);

[[noreturn]] void ThrowInputError(const std::string& file, int line,
                                  const std::string& field,
                                  const std::string& message);

}  // namespace dpba
