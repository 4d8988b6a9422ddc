// The command line of every dpba program: CLI11, GNU-style long options
// (`--name value`), `--help` listing every option, and one set of exit codes
// (README "Exit codes").
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <CLI/CLI.hpp>

namespace dpba {

enum ExitCode : int {
  kExitSuccess = 0,  // the work was done
  kExitFailure = 1,  // bad input (files, config, data) or a failed run
  kExitUsage = 2,    // a bad command line
  // dpba_master: stopped after a checkpoint on SIGUSR1; --resume goes on.
  kExitCheckpointed = 3,
};

// Parses argv into `app`. Returns the exit code to end the program with now:
// kExitSuccess after printing --help, kExitUsage after a usage error (the
// message, unexpected arguments first, and a pointer to --help on stderr);
// nullopt to go on.
std::optional<int> ParseCommandLine(CLI::App* app, int argc, char** argv);

// Accepts an integer option value >= `minimum`, e.g.
// `->check(AtLeast(1))`; the option's help text should say so.
CLI::Validator AtLeast(int64_t minimum);

// Adds `--name VALUE` for an option enum with ToString/FromString overloads
// found by ADL (options.h), its enumerators numbered 0..n-1: VALUE must be one
// of their names, which --help lists with the current *value as the default.
template <class Enum>
CLI::Option* AddEnumOption(CLI::App* app, const std::string& name, Enum* value,
                           const std::string& help) {
  static_assert(std::is_enum_v<Enum>);
  // The names of 0, 1, ... up to the first value whose name does not parse
  // back to it: the one past the last enumerator.
  std::vector<std::string> names;
  for (std::underlying_type_t<Enum> n = 0;; ++n) {
    Enum parsed{};
    const std::string candidate = ToString(static_cast<Enum>(n));
    if (!FromString(candidate, &parsed) || parsed != static_cast<Enum>(n)) {
      break;
    }
    names.push_back(candidate);
  }
  return app
      ->add_option_function<std::string>(
          name, [value](const std::string& text) { FromString(text, value); },
          help)
      ->check(CLI::IsMember(names))
      ->default_str(ToString(*value));
}

// Runs `body` and returns its exit code; an exception from it is printed as
// "<program>: error: <what>" on stderr and gives kExitFailure.
int RunProgram(const std::string& program, const std::function<int()>& body);

}  // namespace dpba
