// The central pba on real RGB-D images: TUM RGB-D fr1_rpy imported by
// dpba_import in its published layout (every 3rd image a keyframe, 60
// keyframes, depth images, loops off), solved with deploy/configs/tum.yaml.
// docs/import.md "pba on TUM RGB-D fr1_rpy" has the measurements behind the
// bounds and why pba ends about 1 cm from the ground truth from any start;
// bench/tum_pba.sh runs them all. Skips when the shared data is absent.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/euroc_data.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

using test_support::kTumFr1RpyDir;

// The drift of bench/tum_import.sh (seed 1): 0.05 deg and 10 % of the step
// per keyframe step, 0.02 deg and 1 mm per frame; ATE 12.99 mm at the start.
constexpr char kDrift[] =
    " --set drift.rotation_sigma_deg=0.05 --set drift.translation_sigma=0.1"
    " --set drift.frame_rotation_sigma_deg=0.02"
    " --set drift.frame_translation_sigma=0.001";
// From the ground truth one level stays near it (measured 2.75 mm after 60
// LM iterations).
constexpr double kMaxAteFromGroundTruth = 0.004;  // m
// From the drifted start 3 levels lower the ATE (measured 12.99 -> 12.31 mm,
// 0.95x; the 0.6x is out of reach: the cost falls along the
// rotation-translation ambiguity of a camera that only turns).
constexpr double kMaxPyramidOverStart = 0.97;

// dpba_import of fr1_rpy into `map`, every 3rd image a keyframe, loops off,
// and `sets` appended.
void ImportFr1Rpy(const fs::path& map, const std::string& sets) {
  const fs::path camera =
      fs::path(DPBA_SOURCE_DIR) / "deploy" / "cameras" / "tum_fr1.yaml";
  const CommandResult import =
      RunCommand(std::string("'") + DPBA_BINARY_DIR +
                 "/bin/dpba_import' --tum " + Quoted(kTumFr1RpyDir) +
                 " --calibration " + Quoted(camera) + " --out " + Quoted(map) +
                 " --set keyframes.every=3 --set loops.enabled=false" + sets);
  ASSERT_EQ(import.exit_code, 0) << import.output;
}

CommandResult RunPba(const fs::path& map, const fs::path& output,
                     const std::string& sets) {
  return RunMaster(
      1, fs::path(DPBA_SOURCE_DIR) / "deploy" / "configs" / "tum.yaml", map,
      output, " --set solver=pba" + sets);
}

TEST(TumPipeline, PbaFromTheGroundTruthStaysNearIt) {
  DPBA_SKIP_WITHOUT_TUM_DATA();
  test_support::ScopedTempDir dir("tum_pipeline_gt_test");
  ASSERT_NO_FATAL_FAILURE(ImportFr1Rpy(dir.File("map"), ""));
  const CommandResult pba = RunPba(dir.File("map"), dir.File("pba"), "");
  ASSERT_EQ(pba.exit_code, 0) << pba.output;
  const double ate_init = StageAte(pba.output, "init");
  const double ate_pba = StageAte(pba.output, "pba");
  ASSERT_GE(ate_init, 0.0) << pba.output;
  ASSERT_GT(ate_pba, 0.0) << pba.output;
  RecordProperty("ate_pba_m", std::to_string(ate_pba));
  EXPECT_LT(ate_init, 1e-6);
  EXPECT_LT(ate_pba, kMaxAteFromGroundTruth);
}

TEST(TumPipeline, PyramidLowersTheAteFromTheDriftedStart) {
  DPBA_SKIP_WITHOUT_TUM_DATA();
  test_support::ScopedTempDir dir("tum_pipeline_drift_test");
  ASSERT_NO_FATAL_FAILURE(ImportFr1Rpy(dir.File("map"), kDrift));
  const CommandResult pba =
      RunPba(dir.File("map"), dir.File("pba"),
             " --set pba.pyramid.levels=3"
             " --set pba.pyramid.coarse_max_iterations=40");
  ASSERT_EQ(pba.exit_code, 0) << pba.output;
  const double ate_init = StageAte(pba.output, "init");
  const double ate_pba = StageAte(pba.output, "pba");
  ASSERT_GT(ate_init, 0.0) << pba.output;
  ASSERT_GT(ate_pba, 0.0) << pba.output;
  RecordProperty("ate_init_pba_m",
                 std::to_string(ate_init) + "/" + std::to_string(ate_pba));
  EXPECT_LT(ate_pba, kMaxPyramidOverStart * ate_init);
}

}  // namespace
}  // namespace dpba
