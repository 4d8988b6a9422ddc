#include "tests/support/check_message.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

namespace dpba {
namespace test_support {
namespace {

bool IsIdentifierChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
}

// The position of `field` as a whole identifier in `message`, or npos.
size_t FindField(const std::string& message, const std::string& field) {
  for (size_t pos = message.find(field); pos != std::string::npos;
       pos = message.find(field, pos + 1)) {
    const size_t end = pos + field.size();
    const bool starts = pos == 0 || !IsIdentifierChar(message[pos - 1]);
    const bool ends = end == message.size() || !IsIdentifierChar(message[end]);
    if (starts && ends) return pos;
  }
  return std::string::npos;
}

}  // namespace

::testing::AssertionResult NamesField(const std::string& message,
                                      const std::string& field) {
  if (field.empty() || FindField(message, field) == std::string::npos) {
    return ::testing::AssertionFailure()
           << "the message \"" << message << "\" does not name " << field;
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult NamesFieldAndValue(const std::string& message,
                                              const std::string& field,
                                              double value) {
  const size_t field_pos = FindField(message, field);
  if (field.empty() || field_pos == std::string::npos) {
    return ::testing::AssertionFailure()
           << "the message \"" << message << "\" does not name " << field;
  }
  const std::string kGot = "got ";
  const size_t got = message.find(kGot, field_pos + field.size());
  if (got == std::string::npos) {
    return ::testing::AssertionFailure()
           << "the message \"" << message << "\" names " << field
           << " but reports no value (\"got <value>\"); expected " << value;
  }
  const char* begin = message.c_str() + got + kGot.size();
  char* end = nullptr;
  const double reported = std::strtod(begin, &end);
  if (end == begin) {
    return ::testing::AssertionFailure()
           << "the message \"" << message << "\" has no number after \"got\"";
  }
  const bool same =
      (std::isnan(value) && std::isnan(reported)) ||
      std::abs(reported - value) <= 1e-6 * std::max(1.0, std::abs(value));
  if (!same) {
    return ::testing::AssertionFailure()
           << "the message \"" << message << "\" reports " << reported
           << " for " << field << ", expected " << value;
  }
  return ::testing::AssertionSuccess();
}

}  // namespace test_support
}  // namespace dpba
