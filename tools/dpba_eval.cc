// dpba_eval: absolute trajectory error (paper eq. 14) of a TUM trajectory
// against TUM ground truth, with the association of `evo_ape tum GT EST -a`.
//
//   dpba_eval GT.tum EST.tum [--align sim3|se3] [--max-time-difference S]
//
// Prints one statistic per line ("pairs N", "rmse X", ...), X in meters.
// Exit codes: 0 success, 1 bad input files or too few pose pairs, 2 bad
// command line.

#include <cstdio>
#include <string>
#include <vector>

#include "common/map/evaluation.h"
#include "common/map/trajectory.h"
#include "common/util/cli.h"

int main(int argc, char** argv) {
  std::string groundtruth_path;
  std::string estimate_path;
  dpba::AteOptions options;
  CLI::App app(
      "Absolute trajectory error (paper eq. 14) of EST against GT, both in "
      "TUM format; prints pairs, rmse, mean, median, std, min, max (m).",
      "dpba_eval");
  app.add_option("GT.tum", groundtruth_path, "ground-truth trajectory")
      ->required();
  app.add_option("EST.tum", estimate_path, "estimated trajectory")->required();
  dpba::AddEnumOption(&app, "--align", &options.alignment,
                      "alignment of EST to GT (eq. 14 aligns in Sim(3))");
  app.add_option("--max-time-difference", options.max_time_difference,
                 "largest timestamp gap of a pose pair, s")
      ->capture_default_str();
  app.callback([&options] {
    std::string why;
    if (!options.Check(&why)) throw CLI::ValidationError(why);
  });
  if (const auto exit_code = dpba::ParseCommandLine(&app, argc, argv)) {
    return *exit_code;
  }

  return dpba::RunProgram("dpba_eval", [&] {
    const std::vector<dpba::TimedPose> groundtruth =
        dpba::ReadTum(groundtruth_path);
    const std::vector<dpba::TimedPose> estimate = dpba::ReadTum(estimate_path);
    const dpba::AteResult ate =
        dpba::ComputeAte(groundtruth, estimate, options);
    std::printf("pairs %zu\n", ate.num_pairs);
    std::printf("rmse %.9g\n", ate.rmse);
    std::printf("mean %.9g\n", ate.mean);
    std::printf("median %.9g\n", ate.median);
    std::printf("std %.9g\n", ate.std);
    std::printf("min %.9g\n", ate.min);
    std::printf("max %.9g\n", ate.max);
    return dpba::kExitSuccess;
  });
}
