#include "common/util/cli.h"

#include <algorithm>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

namespace dpba {

std::optional<int> ParseCommandLine(CLI::App* app, int argc, char** argv) {
  try {
    app->parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app->help();
    return kExitSuccess;
  } catch (const CLI::ParseError& e) {
    // An unexpected argument is reported first: a misspelt option is what
    // leaves the option it meant missing. ExtrasError lists them in reverse.
    std::vector<std::string> unexpected = app->remaining();
    std::reverse(unexpected.begin(), unexpected.end());
    const std::string message =
        unexpected.empty() ? e.what() : CLI::ExtrasError(unexpected).what();
    std::cerr << app->get_name() << ": " << message << "\n"
              << "Run with --help for the options.\n";
    return kExitUsage;
  }
  return std::nullopt;
}

CLI::Validator AtLeast(int64_t minimum) {
  return CLI::Validator(
      [minimum](std::string& text) {
        int64_t value = 0;
        if (CLI::detail::lexical_cast(text, value) && value >= minimum) {
          return std::string();
        }
        return "expected an integer >= " + std::to_string(minimum) + ", got " +
               text;
      },
      "");
}

int RunProgram(const std::string& program, const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << std::endl;
    return kExitFailure;
  }
}

}  // namespace dpba
