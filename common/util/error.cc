#include "common/util/error.h"

namespace dpba {

std::string FormatInputError(const std::string& file, int line,
                             const std::string& field,
                             const std::string& message) {
  std::string text = file;
  if (line > 0) text += ":" + std::to_string(line);
  text += ": ";
  if (!field.empty()) text += "field '" + field + "': ";
  return text + message;
}

void ThrowInputError(const std::string& file, int line,
                     const std::string& field, const std::string& message) {
  throw InputError(FormatInputError(file, line, field, message));
}

}  // namespace dpba
