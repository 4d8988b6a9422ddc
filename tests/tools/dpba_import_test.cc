// Runs the dpba_import binary: its command line, exit codes, and a map from
// the EuRoC stereo data (when present) that reads back.

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "common/map/evaluation.h"
#include "common/map/map_io.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

const fs::path kEurocDir = fs::path(DPBA_SHARED_DATA_DIR) / "euroc_v101";
constexpr size_t kEurocKeyframesWithPose = 99;
constexpr int kMaxPoints = 100;
// The printed ATE of the poses as given, m (rounding of the alignment).
constexpr double kGivenPosesAteTol = 1e-9;
// The drift of DriftsThePosesAgainstTheGroundTruth gives about 0.2 m.
constexpr double kMinDriftedAte = 0.02;
// The printed ATE has 4 significant digits.
constexpr double kPrintedAteRelTol = 1e-3;

CommandResult RunImport(const std::string& args) {
  return RunCommand(std::string("'") + DPBA_BINARY_DIR + "/bin/dpba_import' " +
                    args);
}

std::string Quoted(const fs::path& path) { return "'" + path.string() + "'"; }

// The ATE RMSE of the import summary, m; -1 when it is not printed.
double PrintedAte(const std::string& output) {
  const std::regex ate(
      "ATE of the poses against the ground truth: RMSE ([-+.e0-9]+) m "
      "\\(sim3, ");
  std::smatch match;
  return std::regex_search(output, match, ate) ? std::stod(match[1]) : -1.0;
}

// The EuRoC inputs, left poses from the ground truth.
std::string EurocArgs() {
  return "--images " + Quoted(kEurocDir / "cam0") + " --stereo_images " +
         Quoted(kEurocDir / "cam1") + " --calibration " +
         Quoted(kEurocDir / "cam0" / "sensor.yaml") + " --stereo_calibration " +
         Quoted(kEurocDir / "cam1" / "sensor.yaml") + " --poses " +
         Quoted(kEurocDir / "groundtruth_cam0.tum");
}

TEST(DpbaImport, HelpAndUsageErrors) {
  const CommandResult help = RunImport("--help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  for (const char* option :
       {"--images", "--stereo_images", "--calibration", "--stereo_calibration",
        "--poses", "--groundtruth", "--out", "--max_points", "--max_baseline",
        "observations.max_view_angle_deg", "observations.max_depth_difference",
        "observations.max_shift_px", "loops.enabled",
        "drift.rotation_sigma_deg", "drift.translation_sigma",
        "drift.frame_rotation_sigma_deg", "drift.frame_translation_sigma",
        "drift.seed", "against ground truth"}) {
    EXPECT_NE(help.output.find(option), std::string::npos) << option;
  }
  const CommandResult missing = RunImport("--images a");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  const CommandResult bad_set = RunImport(
      "--images a --stereo_images b --calibration c --stereo_calibration d "
      "--poses e --out f --set stereo.block_size=4");
  EXPECT_EQ(bad_set.exit_code, 2) << bad_set.output;
  EXPECT_NE(bad_set.output.find("block_size"), std::string::npos);
  const CommandResult bad_drift = RunImport(
      "--images a --stereo_images b --calibration c --stereo_calibration d "
      "--poses e --out f --set drift.translation_sigma=-0.1");
  EXPECT_EQ(bad_drift.exit_code, 2) << bad_drift.output;
  EXPECT_NE(bad_drift.output.find("translation_sigma"), std::string::npos);
}

TEST(DpbaImport, WritesAMapOfTheEurocSequenceThatReadsBack) {
  if (!fs::is_directory(kEurocDir)) {
    GTEST_SKIP() << "shared test data not found at " << kEurocDir
                 << " (a fresh clone has no ../shared/data)";
  }
  test_support::ScopedTempDir dir("dpba_import_test");
  const std::string out = dir.File("map");
  // The first image has no ground-truth pose: an error naming it, exit 1.
  const CommandResult strict = RunImport(EurocArgs() + " --out " + Quoted(out));
  EXPECT_EQ(strict.exit_code, 1) << strict.output;
  EXPECT_NE(strict.output.find("1403715273262142976.jpg"), std::string::npos)
      << strict.output;
  EXPECT_FALSE(fs::exists(out));

  const CommandResult run =
      RunImport(EurocArgs() + " --groundtruth " +
                Quoted(kEurocDir / "groundtruth_cam0.tum") + " --out " +
                Quoted(out) + " --max_points " + std::to_string(kMaxPoints) +
                " --set association.skip_images_without_pose=true");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("1 images without a pose skipped"),
            std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("connected components"), std::string::npos);
  EXPECT_NE(run.output.find("import: loops: "), std::string::npos)
      << run.output;
  EXPECT_EQ(run.output.find("drifting the poses"), std::string::npos);
  const double ate = PrintedAte(run.output);
  EXPECT_GE(ate, 0.0) << run.output;
  EXPECT_LT(ate, kGivenPosesAteTol);

  const Map map = ReadMap(out);
  EXPECT_EQ(map.frames.size(), kEurocKeyframesWithPose);
  EXPECT_EQ(map.groundtruth.size(), kEurocKeyframesWithPose);
  EXPECT_EQ(map.camera.model(), CameraModel::kRadTan);
  EXPECT_GT(map.points.size(), map.frames.size() * kMaxPoints / 2);
  EXPECT_LE(map.points.size(), map.frames.size() * kMaxPoints);
  EXPECT_GT(map.observations.size(), map.points.size() / 2);
  // Every candidate observation is kept or dropped by one check. Measured
  // on this data (400 points per keyframe, targets up to 5 m and 90 deg):
  // 1,102,082 candidates, 325,100 dropped by the target's depth, 582,689 by
  // the grey level, so 18 % kept.
  const std::regex counts(
      "observations: (\\d+) candidates, (\\d+) dropped by the target's "
      "depth, (\\d+) by the grey level");
  std::smatch match;
  ASSERT_TRUE(std::regex_search(run.output, match, counts)) << run.output;
  const int64_t candidates = std::stoll(match[1]);
  const int64_t dropped_depth = std::stoll(match[2]);
  const int64_t dropped_grey = std::stoll(match[3]);
  RecordProperty("observation_candidates_dropped_depth_grey",
                 match[1].str() + "/" + match[2].str() + "/" + match[3].str());
  EXPECT_EQ(candidates, static_cast<int64_t>(map.observations.size()) +
                            dropped_depth + dropped_grey);
  EXPECT_GT(dropped_depth, 0);
  EXPECT_GT(dropped_grey, 0);
  EXPECT_GT(static_cast<int64_t>(map.observations.size()), candidates / 10);
  // The brightness offsets b_i of eq. (2), from the pairs' median grey-level
  // differences, each connected component's mean near 0; on this data they
  // spread over tens of grey levels (auto-exposure).
  double b_sum = 0.0;
  double b_min = 0.0;
  double b_max = 0.0;
  for (const Frame& frame : map.frames) {
    EXPECT_EQ(frame.a, 0.0);
    b_sum += frame.b;
    b_min = std::min(b_min, frame.b);
    b_max = std::max(b_max, frame.b);
  }
  RecordProperty("b_range",
                 std::to_string(b_min) + ".." + std::to_string(b_max));
  EXPECT_NEAR(b_sum / static_cast<double>(map.frames.size()), 0.0, 1.0);
  EXPECT_GT(b_max - b_min, 5.0);
  EXPECT_LT(b_max - b_min, 255.0);
  // Loops are measured by default (tests/tools/loop_closure_test.cc checks
  // them against the ground truth), metric, so of scale 1.
  EXPECT_FALSE(map.loops.empty());
  for (const LoopEdge& loop : map.loops) {
    ASSERT_TRUE(loop.a_from_b);
    EXPECT_EQ(loop.a_from_b->scale, 1.0);
  }
}

TEST(DpbaImport, LoopsCanBeTurnedOff) {
  if (!fs::is_directory(kEurocDir)) {
    GTEST_SKIP() << "shared test data not found at " << kEurocDir
                 << " (a fresh clone has no ../shared/data)";
  }
  test_support::ScopedTempDir dir("dpba_import_test");
  const std::string out = dir.File("map");
  const CommandResult run =
      RunImport(EurocArgs() + " --out " + Quoted(out) +
                " --max_points 10 --set association.skip_images_without_pose="
                "true --set loops.enabled=false");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(run.output.find("import: loops: "), std::string::npos)
      << run.output;
  EXPECT_FALSE(fs::exists(fs::path(out) / "loops.csv"));
  EXPECT_TRUE(ReadMap(out).loops.empty());
}

TEST(DpbaImport, DriftsThePosesAgainstTheGroundTruth) {
  if (!fs::is_directory(kEurocDir)) {
    GTEST_SKIP() << "shared test data not found at " << kEurocDir
                 << " (a fresh clone has no ../shared/data)";
  }
  test_support::ScopedTempDir dir("dpba_import_test");
  const std::string out = dir.File("map");
  const CommandResult run = RunImport(
      EurocArgs() + " --groundtruth " +
      Quoted(kEurocDir / "groundtruth_cam0.tum") + " --out " + Quoted(out) +
      " --max_points 10 --set association.skip_images_without_pose=true"
      " --set loops.enabled=false --set drift.rotation_sigma_deg=0.1"
      " --set drift.translation_sigma=0.05"
      " --set drift.frame_rotation_sigma_deg=0.05"
      " --set drift.frame_translation_sigma=0.005 --set drift.seed=3");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("drifting the poses: drift.rotation_sigma_deg "
                            "0.1, drift.translation_sigma 0.05"),
            std::string::npos)
      << run.output;
  // frames.csv holds the drifted poses, and the summary their ATE.
  const Map map = ReadMap(out);
  const AteResult ate =
      ComputeAte(map.groundtruth, FrameTrajectory(map), AteOptions());
  RecordProperty("drifted_ate_m", std::to_string(ate.rmse));
  EXPECT_GT(ate.rmse, kMinDriftedAte);
  EXPECT_NEAR(PrintedAte(run.output), ate.rmse, kPrintedAteRelTol * ate.rmse)
      << run.output;
}

}  // namespace
}  // namespace dpba
