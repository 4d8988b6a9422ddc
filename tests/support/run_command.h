// Runs a program through the shell and captures what it prints, for the
// tests of the programs' command lines and exit codes.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>

namespace dpba {

struct CommandResult {
  int exit_code = -1;  // -1 when the command did not exit normally
  std::string output;  // stdout and stderr
};

// `command` is a shell command line; its stderr is captured with stdout.
inline CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  for (size_t n; (n = fread(buffer, 1, sizeof(buffer), pipe)) > 0;) {
    result.output.append(buffer, n);
  }
  const int status = pclose(pipe);
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  return result;
}

// `path` in single quotes, for a shell command line.
inline std::string Quoted(const std::filesystem::path& path) {
  return "'" + path.string() + "'";
}

// The rmse column of a stage's row in dpba_master's result table, m; -1
// when the row is missing.
inline double StageAte(const std::string& output, const std::string& stage) {
  const std::regex row("\\n  " + stage + " +([0-9.]+) ");
  std::smatch match;
  return std::regex_search(output, match, row) ? std::stod(match[1]) : -1.0;
}

// dpba_master on `ranks` ranks (mpirun, allowed as root and oversubscribed)
// with `config`, `map` and `output` set by --set, and `sets` appended
// (" --set key=value ...").
inline CommandResult RunMaster(int ranks, const std::filesystem::path& config,
                               const std::filesystem::path& map,
                               const std::filesystem::path& output,
                               const std::string& sets) {
  return RunCommand(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
      "OMPI_MCA_rmaps_base_oversubscribe=1 mpirun -np " +
      std::to_string(ranks) + " '" + DPBA_BINARY_DIR + "/bin/dpba_master' " +
      Quoted(config) + " --set " + Quoted("map=" + map.string()) + " --set " +
      Quoted("output=" + output.string()) + sets);
}

}  // namespace dpba
