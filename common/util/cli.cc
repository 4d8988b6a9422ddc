#include "common/util/cli.h"

#include <exception>
#include <iostream>

namespace dpba {

std::optional<int> ParseCommandLine(CLI::App* app, int argc, char** argv) {
  try {
    app->parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app->help();
    return kExitSuccess;
  } catch (const CLI::ParseError& e) {
    std::cerr << app->get_name() << ": " << e.what() << "\n"
              << "Run with --help for the options.\n";
    return kExitUsage;
  }
  return std::nullopt;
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
