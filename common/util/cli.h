// The command line of every dpba program: CLI11, GNU-style long options
// (`--name value`), `--help` listing every option, and one set of exit codes
// (README "Exit codes").
#pragma once

#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace dpba {

enum ExitCode : int {
  kExitSuccess = 0,  // the work was done
  kExitFailure = 1,  // bad input (files, config, data) or a failed run
  kExitUsage = 2,    // a bad command line
};

// Parses argv into `app`. Returns the exit code to end the program with now:
// kExitSuccess after printing --help, kExitUsage after a usage error (the
// message and a pointer to --help on stderr); nullopt to go on.
std::optional<int> ParseCommandLine(CLI::App* app, int argc, char** argv);

// Runs `body` and returns its exit code; an exception from it is printed as
// "<program>: error: <what>" on stderr and gives kExitFailure.
int RunProgram(const std::string& program, const std::function<int()>& body);

}  // namespace dpba
