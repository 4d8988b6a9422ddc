// The whole system on real images: EuRoC V1_01 imported by dpba_import with
// the ground-truth poses under its seeded odometry-like drift, then the
// central pipeline (pgo, augment, pba) and dpba with 3 clusters under
// mpirun, all with deploy/configs/euroc.yaml's solver options. Skips when
// the shared data is absent. bench/euroc_pipeline.sh runs the same at
// several drift sizes.

#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/euroc_data.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

using test_support::kEurocDir;

// The drift: 0.1 deg per axis and 1 % of the step length per keyframe step
// (a random walk), 0.02 deg and 2 mm per axis per frame (0.2 and 0.3 px at
// 3 m, well inside the photometric basin); seed 1 gives an initial ATE of
// 75.6 mm.
constexpr const char* kDrift =
    " --set drift.rotation_sigma_deg=0.1 --set drift.translation_sigma=0.01"
    " --set drift.frame_rotation_sigma_deg=0.02"
    " --set drift.frame_translation_sigma=0.002 --set drift.seed=1";
// Measured at this drift: 24 loops accepted of 112 candidates; ATE init
// 75.6 mm, pgo 25.6 mm (0.34x), pba 27.7 mm (1.08x pgo), dpba 26.5 mm
// (0.96x pba). The bounds:
constexpr int kMinLoops = 15;
constexpr double kMaxPgoOverInit = 0.45;
// pba does not lower the ATE after pgo on this map: from pgo's poses it
// stays in a minimum near them, which costs less than the one near the
// ground truth (docs/import.md "Doubtful"); this bounds how far it may
// move away.
constexpr double kMaxPbaOverPgo = 1.15;
// dpba with 3 clusters against pba, relative.
constexpr double kDpbaAteRelTol = 0.1;
// dpba's outer iterations here (Table 4's 250 in the benchmark).
constexpr int kOuterIterations = 40;

// dpba_master with deploy/configs/euroc.yaml as the config, as
// docs/import.md "Solver options for real images" runs it.
CommandResult RunMaster(int ranks, const fs::path& map, const fs::path& output,
                        const std::string& solver_sets) {
  return dpba::RunMaster(
      ranks, fs::path(DPBA_SOURCE_DIR) / "deploy" / "configs" / "euroc.yaml",
      map, output, solver_sets);
}

TEST(EurocPipeline, LoopsAndPgoCorrectTheDriftAndDpbaMatchesPba) {
  DPBA_SKIP_WITHOUT_EUROC_DATA();
  test_support::ScopedTempDir dir("euroc_pipeline_test");
  const fs::path map = dir.File("map");
  const CommandResult import = RunCommand(
      std::string("'") + DPBA_BINARY_DIR + "/bin/dpba_import' --images " +
      Quoted(kEurocDir / "cam0") + " --stereo_images " +
      Quoted(kEurocDir / "cam1") + " --calibration " +
      Quoted(kEurocDir / "cam0" / "sensor.yaml") + " --stereo_calibration " +
      Quoted(kEurocDir / "cam1" / "sensor.yaml") + " --poses " +
      Quoted(kEurocDir / "groundtruth_cam0.tum") + " --groundtruth " +
      Quoted(kEurocDir / "groundtruth_cam0.tum") + " --out " + Quoted(map) +
      " --set association.skip_images_without_pose=true"
      " --set keyframes.every=1" +
      kDrift);
  ASSERT_EQ(import.exit_code, 0) << import.output;
  std::smatch match;
  ASSERT_TRUE(std::regex_search(import.output, match,
                                std::regex("loops: .*? (\\d+) accepted")))
      << import.output;
  EXPECT_GE(std::stoi(match[1]), kMinLoops);

  const CommandResult pba =
      RunMaster(1, map, dir.File("pba"), " --set solver=pba");
  ASSERT_EQ(pba.exit_code, 0) << pba.output;
  const double ate_init = StageAte(pba.output, "init");
  const double ate_pgo = StageAte(pba.output, "pgo");
  const double ate_pba = StageAte(pba.output, "pba");
  ASSERT_GT(ate_init, 0.0) << pba.output;
  ASSERT_GT(ate_pgo, 0.0) << pba.output;
  ASSERT_GT(ate_pba, 0.0) << pba.output;
  RecordProperty("ate_init_pgo_pba_m", std::to_string(ate_init) + "/" +
                                           std::to_string(ate_pgo) + "/" +
                                           std::to_string(ate_pba));
  EXPECT_LT(ate_pgo, kMaxPgoOverInit * ate_init);
  EXPECT_LT(ate_pba, kMaxPbaOverPgo * ate_pgo);

  const CommandResult dpba =
      RunMaster(4, map, dir.File("dpba"),
                " --set solver=dpba --set clustering.num_clusters=3"
                " --set dpba.max_outer_iterations=" +
                    std::to_string(kOuterIterations));
  ASSERT_EQ(dpba.exit_code, 0) << dpba.output;
  const double ate_dpba = StageAte(dpba.output, "dpba");
  ASSERT_GT(ate_dpba, 0.0) << dpba.output;
  RecordProperty("ate_dpba_m", std::to_string(ate_dpba));
  EXPECT_NEAR(ate_dpba, ate_pba, kDpbaAteRelTol * ate_pba);
}

}  // namespace
}  // namespace dpba
