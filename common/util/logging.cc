#include "common/util/logging.h"

#include <utility>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "common/util/options.h"

namespace dpba {
namespace {

bool ParseLevel(const std::string& name, spdlog::level::level_enum* level) {
  static const std::pair<const char*, spdlog::level::level_enum> kLevels[] = {
      {"trace", spdlog::level::trace},
      {"debug", spdlog::level::debug},
      {"info", spdlog::level::info},
      {"warn", spdlog::level::warn},
      {"error", spdlog::level::err}};
  for (const auto& [level_name, value] : kLevels) {
    if (name == level_name) {
      *level = value;
      return true;
    }
  }
  return false;
}

}  // namespace

bool LoggingOptions::Check(std::string* why) const {
  spdlog::level::level_enum unused;
  return CheckField(ParseLevel(level, &unused), "level",
                    "one of trace, debug, info, warn, error", level, why);
}

void SetupLogging(const std::string& role, int rank,
                  const LoggingOptions& options) {
  const std::string name = role + std::to_string(rank);
  spdlog::drop(name);  // a second call replaces the logger
  auto logger = spdlog::stderr_color_mt(name);
  logger->set_pattern("[%H:%M:%S.%e] [" + role + " " + std::to_string(rank) +
                      "] [%^%l%$] %v");
  spdlog::level::level_enum level = spdlog::level::info;
  ParseLevel(options.level, &level);
  logger->set_level(level);
  spdlog::set_default_logger(logger);
}

}  // namespace dpba
