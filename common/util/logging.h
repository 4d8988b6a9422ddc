// spdlog set-up with a pattern that shows the role and the MPI rank.
#pragma once

#include <string>

namespace dpba {

struct LoggingOptions {
  std::string level = "info";  // trace | debug | info | warn | error

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("level", &level, "trace | debug | info | warn | error");
  }
  bool Check(std::string* why) const;
};

// Sets the default logger: "[time] [role rank] [level] message" to stderr;
// a later call replaces it.
void SetupLogging(const std::string& role, int rank,
                  const LoggingOptions& options);

}  // namespace dpba
