// Runs the dpba_import binary: its command line, exit codes, and a map from
// the EuRoC stereo data (when present) that reads back, also with depth
// images made from the stereo pair.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/map/evaluation.h"
#include "common/map/map_io.h"
#include "import/euroc_calibration.h"
#include "import/image_sequence.h"
#include "import/stereo_depth.h"
#include "tests/support/euroc_data.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

using test_support::kEurocDir;

constexpr size_t kEurocKeyframesWithPose = 99;
constexpr int kMaxPoints = 100;
// The printed ATE of the poses as given, m (rounding of the alignment).
constexpr double kGivenPosesAteTol = 1e-9;
// The drift of DriftsThePosesAgainstTheGroundTruth gives about 0.2 m.
constexpr double kMinDriftedAte = 0.02;
// The printed ATE has 4 significant digits.
constexpr double kPrintedAteRelTol = 1e-3;
constexpr double kTumDepthScale = 5000.0;  // depth image values per metre
// Depth images made from the stereo pair against the stereo import: a
// point's inv_dist differs by the 0.1 mm rounding of z (2.8e-4 of the
// nearest 0.36 m); nearly all stereo points are found again (those beyond
// the 16 bits, 13.1 m, are lost); point and observation counts differ by
// about 1e-3 (measured: below), loops by a few.
constexpr double kMaxDepthImageRelError = 1e-3;
constexpr double kMinCommonPoints = 0.98;
constexpr double kMaxCountRelDifference = 0.03;
constexpr double kMaxLoopsDifference = 0.2;

CommandResult RunImport(const std::string& args) {
  return RunCommand(std::string("'") + DPBA_BINARY_DIR + "/bin/dpba_import' " +
                    args);
}

// The ATE RMSE of the import summary, m; -1 when it is not printed.
double PrintedAte(const std::string& output) {
  const std::regex ate(
      "ATE of the poses against the ground truth: RMSE ([-+.e0-9]+) m "
      "\\(sim3, ");
  std::smatch match;
  return std::regex_search(output, match, ate) ? std::stod(match[1]) : -1.0;
}

// The EuRoC left images, calibration and poses (from the ground truth);
// the images are keyframes already, so each is kept.
std::string EurocLeftArgs() {
  return "--images " + Quoted(kEurocDir / "cam0") + " --calibration " +
         Quoted(kEurocDir / "cam0" / "sensor.yaml") + " --poses " +
         Quoted(kEurocDir / "groundtruth_cam0.tum") +
         " --set keyframes.every=1";
}

// The EuRoC inputs with the stereo pair.
std::string EurocArgs() {
  return EurocLeftArgs() + " --stereo_images " + Quoted(kEurocDir / "cam1") +
         " --stereo_calibration " + Quoted(kEurocDir / "cam1" / "sensor.yaml");
}

// The EuRoC inputs with the depth images in `depth_dir` at the TUM scale.
std::string EurocRgbdArgs(const fs::path& depth_dir) {
  return EurocLeftArgs() + " --depth_images " + Quoted(depth_dir) +
         " --depth_scale " + std::to_string(static_cast<int>(kTumDepthScale));
}

// Writes a depth image in the TUM RGB-D convention for every EuRoC left
// image into `dir`, named by its timestamp: `make(image, frame)` gives its
// values (CV_16U).
template <class Make>
void WriteDepthImages(const fs::path& dir, Make make) {
  fs::create_directories(dir);
  const std::vector<importer::SequenceImage> images =
      importer::ListImages((kEurocDir / "cam0").string());
  for (size_t i = 0; i < images.size(); ++i) {
    ASSERT_TRUE(cv::imwrite(
        (dir / (std::to_string(images[i].timestamp_ns) + ".png")).string(),
        make(images[i], i)));
  }
}

// The EuRoC stereo pair's z-depth (StereoRig, default options) of each left
// image as a depth image: value = z * kTumDepthScale, 0 where the pair has
// none or beyond the 16 bits (13.1 m).
void WriteStereoDepthImages(const fs::path& dir) {
  const importer::EurocCamera left =
      importer::ReadEurocCamera((kEurocDir / "cam0" / "sensor.yaml").string());
  const importer::EurocCamera right =
      importer::ReadEurocCamera((kEurocDir / "cam1" / "sensor.yaml").string());
  const importer::StereoRig rig(
      left.camera, right.camera,
      importer::RightFromLeft(left, "cam0", right, "cam1"),
      importer::StereoDepthOptions());
  const std::vector<importer::SequenceImage> right_images =
      importer::ListImages((kEurocDir / "cam1").string());
  WriteDepthImages(dir, [&](const importer::SequenceImage& image, size_t) {
    const std::vector<importer::SequenceImage> pair = importer::MatchImages(
        {{image, SE3()}}, right_images, 1e-3, "stereo image");
    const cv::Mat grey = importer::LoadGreyImage(image.path, left.camera);
    const importer::StereoPairDepth depth(
        rig, rig.ComputeDisparity(
                 grey, importer::LoadGreyImage(pair[0].path, right.camera)));
    cv::Mat values(grey.size(), CV_16UC1, cv::Scalar(0));
    for (int v = 0; v < values.rows; ++v) {
      for (int u = 0; u < values.cols; ++u) {
        const std::optional<Vec3> point = depth.PointAt(Vec2(u, v));
        if (!point) continue;
        const long value = std::lround(point->z() * kTumDepthScale);
        if (value > 0 && value <= UINT16_MAX) {
          values.at<uint16_t>(v, u) = static_cast<uint16_t>(value);
        }
      }
    }
    return values;
  });
}

// A summary count of the import output, -1 when it is not printed.
int64_t PrintedCount(const std::string& output, const std::string& pattern) {
  std::smatch match;
  return std::regex_search(output, match, std::regex(pattern))
             ? std::stoll(match[1])
             : -1;
}

TEST(DpbaImport, HelpAndUsageErrors) {
  const CommandResult help = RunImport("--help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  for (const char* option : {"--tum",
                             "--euroc",
                             "--images",
                             "--stereo_images",
                             "--calibration",
                             "--stereo_calibration",
                             "--depth_images",
                             "--depth_scale",
                             "TUM RGB-D",
                             "--poses",
                             "--groundtruth",
                             "--out",
                             "--max_points",
                             "--max_baseline",
                             "observations.max_view_angle_deg",
                             "observations.max_depth_difference",
                             "observations.max_shift_px",
                             "observations.max_per_point",
                             "keyframes.every",
                             "tum.max_depth_time_difference",
                             "loops.enabled",
                             "loops.candidates.max_per_keyframe",
                             "loops.candidates.max_shared_observations",
                             "drift.rotation_sigma_deg",
                             "drift.translation_sigma",
                             "drift.frame_rotation_sigma_deg",
                             "drift.frame_translation_sigma",
                             "drift.seed",
                             "against ground truth"}) {
    EXPECT_NE(help.output.find(option), std::string::npos) << option;
  }
  const CommandResult missing = RunImport("--images a");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  // Exactly one depth source, and a finite depth scale > 0.
  const std::string common = "--images a --calibration c --poses e --out f";
  for (const std::string& sources :
       {std::string(),
        std::string(" --stereo_images b --stereo_calibration d"
                    " --depth_images g --depth_scale 5000"),
        std::string(" --stereo_images b --depth_scale 5000"),
        std::string(" --depth_images g")}) {
    const CommandResult run = RunImport(common + sources);
    EXPECT_EQ(run.exit_code, 2) << sources << ": " << run.output;
    for (const char* option : {"--stereo_images", "--stereo_calibration",
                               "--depth_images", "--depth_scale"}) {
      EXPECT_NE(run.output.find(option), std::string::npos)
          << sources << ": " << run.output;
    }
  }
  for (const char* scale : {"0", "-1", "nan", "inf"}) {
    const CommandResult bad_scale =
        RunImport(common + " --depth_images g --depth_scale " + scale);
    EXPECT_EQ(bad_scale.exit_code, 2) << scale << ": " << bad_scale.output;
    EXPECT_NE(bad_scale.output.find("--depth_scale"), std::string::npos)
        << scale << ": " << bad_scale.output;
    EXPECT_NE(bad_scale.output.find("finite and > 0"), std::string::npos)
        << scale << ": " << bad_scale.output;
  }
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
  // One layout: --tum (with its camera), --euroc or --images.
  for (const auto& [args, named] :
       std::vector<std::pair<std::string, std::string>>{
           {"--out f", "--tum"},
           {"--tum a --out f", "--calibration"},
           {"--tum a --euroc b --calibration c --out f", "--euroc"},
           {"--euroc b --calibration c --out f", "--calibration"},
           {"--euroc b --stereo_images c --out f", "--images"},
           {"--images a --calibration c --depth_images g --depth_scale 5000 "
            "--out f",
            "--poses"}}) {
    const CommandResult run = RunImport(args);
    EXPECT_EQ(run.exit_code, 2) << args << ": " << run.output;
    EXPECT_NE(run.output.find(named), std::string::npos)
        << args << ": " << run.output;
  }
}

TEST(DpbaImport, WritesAMapOfTheEurocSequenceThatReadsBack) {
  DPBA_SKIP_WITHOUT_EUROC_DATA();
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
  EXPECT_NE(run.output.find("(1 without a pose skipped,"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("connected components"), std::string::npos);
  EXPECT_NE(run.output.find("import: loops: "), std::string::npos)
      << run.output;
  EXPECT_EQ(run.output.find("drifting the poses"), std::string::npos);
  EXPECT_TRUE(std::regex_search(
      run.output,
      std::regex("import: times: images [0-9.]+ s, keyframes [0-9.]+ s, "
                 "depth [0-9.]+ "
                 "s, points [0-9.]+ s, loop features [0-9.]+ s, "
                 "observations [0-9.]+ s, loops [0-9.]+ s, "
                 "writing [0-9.]+ s")))
      << run.output;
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
      "depth, (\\d+) by the grey level, (\\d+) by the bound per point");
  std::smatch match;
  ASSERT_TRUE(std::regex_search(run.output, match, counts)) << run.output;
  const int64_t candidates = std::stoll(match[1]);
  const int64_t dropped_depth = std::stoll(match[2]);
  const int64_t dropped_grey = std::stoll(match[3]);
  const int64_t dropped_bound = std::stoll(match[4]);
  RecordProperty("observation_candidates_dropped_depth_grey",
                 match[1].str() + "/" + match[2].str() + "/" + match[3].str());
  EXPECT_EQ(candidates, static_cast<int64_t>(map.observations.size()) +
                            dropped_depth + dropped_grey + dropped_bound);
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

// Depth images made from the stereo pair itself give the stereo import's
// map up to their 0.2 mm steps: the same selected pixels, points of the
// same distance, and (the target's depth taken at the nearest original
// pixel, not the nearest rectified one) about as many observations and
// loops. Measured at 100 points per keyframe: stereo 8054 points, 44873
// observations, 23 loops; depth images 8043 points (the 11 others lie
// beyond 13.1 m), 44865 observations, 23 loops.
TEST(DpbaImport, ImportsDepthImagesLikeTheStereoPairTheyCameFrom) {
  DPBA_SKIP_WITHOUT_EUROC_DATA();
  test_support::ScopedTempDir dir("dpba_import_test");
  WriteStereoDepthImages(dir.path() / "depth");
  const std::string options =
      " --max_points " + std::to_string(kMaxPoints) +
      " --set association.skip_images_without_pose=true";
  const CommandResult stereo =
      RunImport(EurocArgs() + " --out " + Quoted(dir.File("stereo")) + options);
  ASSERT_EQ(stereo.exit_code, 0) << stereo.output;
  const CommandResult rgbd =
      RunImport(EurocRgbdArgs(dir.path() / "depth") + " --out " +
                Quoted(dir.File("rgbd")) + options);
  ASSERT_EQ(rgbd.exit_code, 0) << rgbd.output;
  const Map stereo_map = ReadMap(dir.File("stereo"));
  const Map rgbd_map = ReadMap(dir.File("rgbd"));
  ASSERT_EQ(rgbd_map.frames.size(), kEurocKeyframesWithPose);

  // The points of one host pixel in both maps agree to the depth steps.
  std::map<std::pair<FrameId, std::pair<double, double>>, double>
      stereo_inv_dist;
  for (const Point& point : stereo_map.points) {
    stereo_inv_dist[{point.host, {point.uv_host.x(), point.uv_host.y()}}] =
        point.inv_dist_host;
  }
  size_t num_common = 0;
  for (const Point& point : rgbd_map.points) {
    const auto it = stereo_inv_dist.find(
        {point.host, {point.uv_host.x(), point.uv_host.y()}});
    if (it == stereo_inv_dist.end()) continue;
    ++num_common;
    EXPECT_NEAR(point.inv_dist_host, it->second,
                kMaxDepthImageRelError * it->second);
  }
  const std::string loops = "(\\d+) accepted";
  const int64_t stereo_loops = PrintedCount(stereo.output, loops);
  const int64_t rgbd_loops = PrintedCount(rgbd.output, loops);
  RecordProperty("stereo_points_observations_loops",
                 std::to_string(stereo_map.points.size()) + "/" +
                     std::to_string(stereo_map.observations.size()) + "/" +
                     std::to_string(stereo_loops));
  RecordProperty("rgbd_points_observations_loops",
                 std::to_string(rgbd_map.points.size()) + "/" +
                     std::to_string(rgbd_map.observations.size()) + "/" +
                     std::to_string(rgbd_loops));
  EXPECT_GT(num_common, kMinCommonPoints * stereo_map.points.size());
  EXPECT_NEAR(static_cast<double>(rgbd_map.points.size()),
              static_cast<double>(stereo_map.points.size()),
              kMaxCountRelDifference * stereo_map.points.size());
  EXPECT_NEAR(static_cast<double>(rgbd_map.observations.size()),
              static_cast<double>(stereo_map.observations.size()),
              kMaxCountRelDifference * stereo_map.observations.size());
  EXPECT_GT(rgbd_loops, 0) << rgbd.output;
  EXPECT_NEAR(static_cast<double>(rgbd_loops),
              static_cast<double>(stereo_loops),
              kMaxLoopsDifference * stereo_loops);
}

// A depth image of another size or type, or a missing one: an error
// naming it (or the image without one), exit 1, and no map.
TEST(DpbaImport, RejectsABadOrMissingDepthImageNamingIt) {
  DPBA_SKIP_WITHOUT_EUROC_DATA();
  constexpr size_t kBadFrame = 5;
  const importer::EurocCamera left =
      importer::ReadEurocCamera((kEurocDir / "cam0" / "sensor.yaml").string());
  const int w = left.camera.width();
  const int h = left.camera.height();
  const std::vector<importer::SequenceImage> images =
      importer::ListImages((kEurocDir / "cam0").string());
  const std::string bad_name =
      std::to_string(images[kBadFrame].timestamp_ns) + ".png";
  struct Case {
    const char* what;
    cv::Mat bad;  // empty: the depth image is missing
    std::string named;
  };
  for (const Case& c :
       {Case{"another size", cv::Mat(h, w + 2, CV_16UC1, cv::Scalar(0)),
             bad_name},
        Case{"8-bit", cv::Mat(h, w, CV_8UC1, cv::Scalar(0)), bad_name},
        Case{"missing", cv::Mat(),
             fs::path(images[kBadFrame].path).filename().string()}}) {
    test_support::ScopedTempDir dir("dpba_import_test");
    const fs::path depth_dir = dir.path() / "depth";
    WriteDepthImages(depth_dir, [&](const importer::SequenceImage&, size_t i) {
      return i == kBadFrame && !c.bad.empty()
                 ? c.bad
                 : cv::Mat(h, w, CV_16UC1, cv::Scalar(0));
    });
    if (c.bad.empty()) fs::remove(depth_dir / bad_name);
    const std::string out = dir.File("map");
    const CommandResult run =
        RunImport(EurocRgbdArgs(depth_dir) + " --out " + Quoted(out) +
                  " --set association.skip_images_without_pose=true");
    EXPECT_EQ(run.exit_code, 1) << c.what << ": " << run.output;
    EXPECT_NE(run.output.find(c.named), std::string::npos)
        << c.what << ": " << run.output;
    EXPECT_FALSE(fs::exists(out)) << c.what;
  }
}

TEST(DpbaImport, LoopsCanBeTurnedOff) {
  DPBA_SKIP_WITHOUT_EUROC_DATA();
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
  DPBA_SKIP_WITHOUT_EUROC_DATA();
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
