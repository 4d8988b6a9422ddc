// dpba_eval: absolute trajectory error (paper eq. 14) of a TUM trajectory
// against TUM ground truth, with the association of `evo_ape tum GT EST -a`.
//
//   dpba_eval GT.tum EST.tum [--align sim3|se3] [--max-time-difference S]
//
// Prints one statistic per line ("pairs N", "rmse X", ...), X in meters.
// Exit codes: 0 success, 1 bad input files, 2 bad command line.

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "common/map/evaluation.h"
#include "common/map/trajectory.h"

namespace {

constexpr int kExitInputError = 1;
constexpr int kExitUsage = 2;

void PrintUsage(std::FILE* out) {
  std::fprintf(out,
               "usage: dpba_eval GT.tum EST.tum [--align sim3|se3] "
               "[--max-time-difference S]\n"
               "  --align                  alignment of EST to GT (default "
               "sim3, eq. 14)\n"
               "  --max-time-difference S  largest stamp gap of a pose pair, "
               "seconds (default 0.01)\n");
}

int UsageError(const std::string& message) {
  std::fprintf(stderr, "dpba_eval: %s\n", message.c_str());
  PrintUsage(stderr);
  return kExitUsage;
}

bool ParseDouble(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(text.c_str(), &end);
  return errno == 0 && end == text.c_str() + text.size();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> positional;
  dpba::AteOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      PrintUsage(stdout);
      return 0;
    }
    if (arg == "--align" || arg == "--max-time-difference") {
      if (i + 1 >= argc) return UsageError(arg + " needs a value");
      const std::string value = argv[++i];
      if (arg == "--align") {
        if (!dpba::FromString(value, &options.alignment)) {
          return UsageError("--align must be sim3 or se3, got '" + value + "'");
        }
      } else if (!ParseDouble(value, &options.max_time_difference)) {
        return UsageError("--max-time-difference expects a number, got '" +
                          value + "'");
      }
    } else if (arg.size() > 1 && arg[0] == '-') {
      return UsageError("unknown option '" + arg + "'");
    } else {
      positional.push_back(arg);
    }
  }
  if (positional.size() != 2) {
    return UsageError("expected GT.tum and EST.tum, got " +
                      std::to_string(positional.size()) + " file argument(s)");
  }
  std::string why;
  if (!options.Check(&why)) return UsageError(why);

  try {
    const std::vector<dpba::TimedPose> groundtruth =
        dpba::ReadTum(positional[0]);
    const std::vector<dpba::TimedPose> estimate = dpba::ReadTum(positional[1]);
    const dpba::AteResult ate =
        dpba::ComputeAte(groundtruth, estimate, options);
    std::printf("pairs %zu\n", ate.num_pairs);
    std::printf("rmse %.9g\n", ate.rmse);
    std::printf("mean %.9g\n", ate.mean);
    std::printf("median %.9g\n", ate.median);
    std::printf("std %.9g\n", ate.std);
    std::printf("min %.9g\n", ate.min);
    std::printf("max %.9g\n", ate.max);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dpba_eval: %s\n", e.what());
    return kExitInputError;
  }
  return 0;
}
