#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "common/geometry/geometry.h"
#include "common/geometry/image.h"
#include "common/geometry/point_selection.h"
#include "common/map/map_io.h"
#include "common/synth/scene_generator.h"
#include "common/util/error.h"
#include "common/util/options.h"
#include "tests/support/check_message.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace synth {
namespace {

namespace fs = std::filesystem;

constexpr std::array<std::array<int, 2>, 8> kPattern = {
    {{0, -2}, {-1, -1}, {1, -1}, {-2, 0}, {0, 0}, {2, 0}, {-1, 1}, {0, 2}}};

// Median and RMS |residual| at ground truth, grey levels, with image noise
// sigma 1 (the noise alone gives about 0.95 and 1.45: |N(0, 2)| and the
// rounding to 8 bit); the rest is the bilinear interpolation and the
// pattern model, bounded by the observation filters.
constexpr double kMaxMedianResidual = 1.8;
constexpr double kMaxRmsResidual = 3.0;
// A depth error of this factor must raise the median residual above
// kMinWrongDepthFactor times the ground-truth one: the texture is informative.
constexpr double kWrongDepthFactor = 1.3;
constexpr double kMinWrongDepthFactor = 2.0;
// Reprojection displacement of the odometry init inside a window, px.
constexpr double kMaxMedianWindowErrorPx = 0.3;
constexpr double kMaxP95WindowErrorPx = 1.0;
// Positions of a drift-free init agree with ground truth to this, m.
constexpr double kDriftFreeAteTol = 1e-9;
// Loop measurements: their noise is 0.2 deg, 1 cm and 0.5% (tiny preset).
constexpr double kLoopRotationTolRad = 0.02;
constexpr double kLoopTranslationTol = 0.05;
constexpr double kLoopScaleRelTol = 0.03;

using test_support::NamesField;
using test_support::NamesFieldAndValue;
using test_support::ScopedTempDir;

constexpr char kTempPrefix[] = "dpba_synth_test";

SceneGeneratorOptions TinyOptions(
    const std::vector<std::string>& overrides = {}) {
  SceneGeneratorOptions options = PresetOptions("tiny");
  ApplyOverrides(overrides, "test", &options);
  return options;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in),
                     std::istreambuf_iterator<char>());
}

// Relative path -> content of every file below `root`.
std::vector<std::pair<std::string, std::string>> ReadTree(
    const std::string& root) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    files.emplace_back(fs::relative(entry.path(), root).string(),
                       ReadFile(entry.path()));
  }
  std::sort(files.begin(), files.end());
  return files;
}

double Median(std::vector<double> values) {
  EXPECT_FALSE(values.empty());
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2,
                   values.end());
  return values[values.size() / 2];
}

double Percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return values[static_cast<size_t>(q * (values.size() - 1))];
}

// Photometric residuals of all observations' pattern centres (or all
// pattern pixels) at ground truth, with each point's inverse distance
// multiplied by `depth_factor`.
std::vector<double> GroundTruthResiduals(const SyntheticMap& synthetic,
                                         double depth_factor, bool pattern) {
  const Map& map = synthetic.map;
  std::vector<Image> images;
  for (const cv::Mat& mat : synthetic.images) images.emplace_back(mat);
  std::vector<double> residuals;
  for (const Observation& obs : map.observations) {
    const int64_t q = map.PointIndex(obs.point);
    const Point& point = map.points[q];
    const int64_t i = map.FrameIndex(point.host);
    const int64_t j = map.FrameIndex(obs.target);
    const SE3 target_from_host = synthetic.cam_from_world_true[j] *
                                 synthetic.cam_from_world_true[i].Inverse();
    const double inv_dist = synthetic.inv_dist_true[q] * depth_factor;
    const double gain = std::exp(synthetic.a_true[j] - synthetic.a_true[i]);
    for (const auto& offset : kPattern) {
      if (!pattern && (offset[0] != 0 || offset[1] != 0)) continue;
      const Vec2 uv_host = point.uv_host + Vec2(offset[0], offset[1]);
      Vec3 bearing;
      Vec2 uv;
      if (!map.camera.Unproject(uv_host, &bearing)) {
        ADD_FAILURE() << "cannot unproject a pattern pixel";
        continue;
      }
      if (!map.camera.Project(target_from_host * (bearing / inv_dist), &uv) ||
          !images[j].InBounds(uv.x(), uv.y(), 0.0)) {
        continue;
      }
      const double host_value = images[i].Intensity(
          static_cast<int>(uv_host.x()), static_cast<int>(uv_host.y()));
      const double target_value = images[j].InterpolateIntensity(
          uv.x(), uv.y(), ImageInterpolation::kBilinear);
      residuals.push_back(std::abs((target_value - synthetic.b_true[j]) -
                                   gain * (host_value - synthetic.b_true[i])));
    }
  }
  return residuals;
}

std::vector<Vec3> Centers(const std::vector<SE3>& cam_from_world) {
  std::vector<Vec3> centers;
  for (const SE3& pose : cam_from_world)
    centers.push_back(pose.Inverse().translation);
  return centers;
}

double AlignedAte(const SyntheticMap& synthetic) {
  std::vector<SE3> init;
  for (const Frame& frame : synthetic.map.frames)
    init.push_back(frame.cam_from_world);
  const std::vector<Vec3> estimate = Centers(init);
  const std::vector<Vec3> truth = Centers(synthetic.cam_from_world_true);
  const Sim3 truth_from_estimate = UmeyamaAlignment(estimate, truth, true);
  double sum2 = 0.0;
  for (size_t k = 0; k < truth.size(); ++k) {
    sum2 += (truth_from_estimate * estimate[k] - truth[k]).squaredNorm();
  }
  return std::sqrt(sum2 / truth.size());
}

TEST(SceneGenerator, SameSeedGivesIdenticalFiles) {
  const ScopedTempDir dir(kTempPrefix);
  const std::vector<std::string> small = {"path.num_keyframes=12"};
  WriteSyntheticMap(GenerateSyntheticMap(TinyOptions(small)), dir.File("a"));
  WriteSyntheticMap(GenerateSyntheticMap(TinyOptions(small)), dir.File("b"));
  std::vector<std::string> other = small;
  other.push_back("seed=2");
  WriteSyntheticMap(GenerateSyntheticMap(TinyOptions(other)), dir.File("c"));

  const auto a = ReadTree(dir.File("a"));
  const auto b = ReadTree(dir.File("b"));
  const auto c = ReadTree(dir.File("c"));
  ASSERT_GE(a.size(), 12u + 5u);
  EXPECT_TRUE(a == b);
  ASSERT_EQ(a.size(), c.size());
  int differing = 0;
  for (size_t i = 0; i < a.size(); ++i) differing += a[i].second != c[i].second;
  // Every image and every csv except possibly the empty loops file.
  EXPECT_GE(differing, 12 + 3);
}

class GroundTruthResidualTest : public ::testing::TestWithParam<std::string> {};

TEST_P(GroundTruthResidualTest, ResidualsAreAtNoiseLevel) {
  std::vector<std::string> overrides = {"camera.model=" + GetParam()};
  if (GetParam() == "kannala_brandt") {
    overrides.push_back("camera.distortion=[0.01, -0.005, 0.001, -0.0002]");
    overrides.push_back("camera.intrinsics=[90, 90, 79.5, 59.5]");
  } else if (GetParam() == "radtan") {
    overrides.push_back("camera.distortion=[-0.28, 0.074, 0.0002, 0.00002]");
  }
  const SyntheticMap synthetic = GenerateSyntheticMap(TinyOptions(overrides));
  ASSERT_GT(synthetic.map.observations.size(), 1000u);

  const double centre = Median(GroundTruthResiduals(synthetic, 1.0, false));
  const std::vector<double> pattern =
      GroundTruthResiduals(synthetic, 1.0, true);
  const double all = Median(pattern);
  double sum2 = 0.0;
  for (double r : pattern) sum2 += r * r;
  const double wrong =
      Median(GroundTruthResiduals(synthetic, kWrongDepthFactor, false));
  EXPECT_LT(centre, kMaxMedianResidual);
  EXPECT_LT(all, kMaxMedianResidual);
  EXPECT_LT(std::sqrt(sum2 / pattern.size()), kMaxRmsResidual);
  EXPECT_GT(wrong, kMinWrongDepthFactor * centre);
}

INSTANTIATE_TEST_SUITE_P(CameraModels, GroundTruthResidualTest,
                         ::testing::Values("pinhole", "kannala_brandt",
                                           "radtan"));

TEST(SceneGenerator, InitAteGrowsWithDrift) {
  const std::vector<std::string> fast = {"imaging.supersampling=1",
                                         "points.num_points=20"};
  std::vector<std::string> off = fast;
  off.insert(off.end(), {"drift.rotation_sigma_deg=0",
                         "drift.translation_sigma=0", "drift.scale_sigma=0"});
  std::vector<std::string> strong = fast;
  strong.insert(strong.end(),
                {"drift.rotation_sigma_deg=0.15",
                 "drift.translation_sigma=0.02", "drift.scale_sigma=0.03"});
  const double ate_off = AlignedAte(GenerateSyntheticMap(TinyOptions(off)));
  const double ate_default =
      AlignedAte(GenerateSyntheticMap(TinyOptions(fast)));
  const double ate_strong =
      AlignedAte(GenerateSyntheticMap(TinyOptions(strong)));
  EXPECT_LT(ate_off, kDriftFreeAteTol);
  EXPECT_GT(ate_default, 1e-3);
  EXPECT_GT(ate_strong, 2.0 * ate_default);
}

TEST(SceneGenerator, InitIsLocallyConsistent) {
  // Without depth noise, the displacement of each observation's projection
  // under the init (poses and host-scaled inverse distance) against ground
  // truth measures the relative-pose error inside the window.
  const SyntheticMap synthetic =
      GenerateSyntheticMap(TinyOptions({"drift.inv_dist_sigma=0"}));
  const Map& map = synthetic.map;
  std::vector<double> errors;
  for (const Observation& obs : map.observations) {
    const int64_t q = map.PointIndex(obs.point);
    const Point& point = map.points[q];
    const int64_t i = map.FrameIndex(point.host);
    const int64_t j = map.FrameIndex(obs.target);
    Vec3 bearing;
    ASSERT_TRUE(map.camera.Unproject(point.uv_host, &bearing));
    const SE3 true_j_from_i = synthetic.cam_from_world_true[j] *
                              synthetic.cam_from_world_true[i].Inverse();
    const SE3 init_j_from_i =
        map.frames[j].cam_from_world * map.frames[i].cam_from_world.Inverse();
    Vec2 uv_true, uv_init;
    ASSERT_TRUE(map.camera.Project(
        true_j_from_i * (bearing / synthetic.inv_dist_true[q]), &uv_true));
    ASSERT_TRUE(map.camera.Project(
        init_j_from_i * (bearing / point.inv_dist_host), &uv_init));
    errors.push_back((uv_true - uv_init).norm());
  }
  EXPECT_LT(Median(errors), kMaxMedianWindowErrorPx);
  EXPECT_LT(Percentile(errors, 0.95), kMaxP95WindowErrorPx);
  // The inverse distances live in the host's odometry scale.
  for (size_t q = 0; q < map.points.size(); ++q) {
    const int64_t i = map.FrameIndex(map.points[q].host);
    EXPECT_NEAR(map.points[q].inv_dist_host * synthetic.odometry_scale[i],
                synthetic.inv_dist_true[q], 1e-12);
  }
}

TEST(SceneGenerator, LoopsConnectDifferentLaps) {
  const SceneGeneratorOptions options = TinyOptions();
  const SyntheticMap synthetic = GenerateSyntheticMap(options);
  const Map& map = synthetic.map;
  ASSERT_GE(map.loops.size(), 3u);
  for (const LoopEdge& loop : map.loops) {
    const int64_t a = map.FrameIndex(loop.a);
    const int64_t b = map.FrameIndex(loop.b);
    EXPECT_LT(synthetic.lap[a], synthetic.lap[b]);
    const SE3 a_from_b = synthetic.cam_from_world_true[a] *
                         synthetic.cam_from_world_true[b].Inverse();
    EXPECT_LE(a_from_b.translation.norm(), options.loops.max_distance);
    ASSERT_TRUE(loop.a_from_b.has_value());
    const Sim3& measured = *loop.a_from_b;
    EXPECT_LT(LogSO3(a_from_b.rotation.conjugate() * measured.rotation).norm(),
              kLoopRotationTolRad);
    const double sigma_a = synthetic.odometry_scale[a];
    const double sigma_b = synthetic.odometry_scale[b];
    EXPECT_LT((measured.translation - sigma_a * a_from_b.translation).norm(),
              kLoopTranslationTol);
    EXPECT_NEAR(measured.scale / (sigma_a / sigma_b), 1.0, kLoopScaleRelTol);
  }
}

TEST(SceneGenerator, ObservationsStayInWindowAndImage) {
  const SceneGeneratorOptions options = TinyOptions();
  const SyntheticMap synthetic = GenerateSyntheticMap(options);
  const Map& map = synthetic.map;
  const int window = options.observations.window_size;
  ASSERT_GT(map.points.size(), 20u * map.frames.size());
  std::vector<int> num_obs(map.points.size(), 0);
  std::set<std::pair<PointId, FrameId>> unique;
  for (const Observation& obs : map.observations) {
    const Point& point = map.points[map.PointIndex(obs.point)];
    EXPECT_GT(obs.target, point.host);
    EXPECT_LT(obs.target, point.host + window);
    EXPECT_TRUE(unique.insert({obs.point, obs.target}).second);
    ++num_obs[map.PointIndex(obs.point)];
  }
  for (size_t q = 0; q < map.points.size(); ++q) {
    const Point& point = map.points[q];
    EXPECT_GT(point.inv_dist_host, 0.0);
    EXPECT_TRUE(map.camera.IsInImage(point.uv_host, options.points.border));
    EXPECT_GE(num_obs[q], 1);
  }
  EXPECT_EQ(synthetic.inv_dist_true.size(), map.points.size());
  EXPECT_EQ(synthetic.images.size(), map.frames.size());
}

TEST(SceneGenerator, WrittenMapReadsBack) {
  const ScopedTempDir dir(kTempPrefix);
  const SyntheticMap synthetic =
      GenerateSyntheticMap(TinyOptions({"path.num_keyframes=12"}));
  WriteSyntheticMap(synthetic, dir.File("map"));
  const Map map = ReadMap(dir.File("map"));
  ASSERT_EQ(map.frames.size(), synthetic.map.frames.size());
  EXPECT_EQ(map.points.size(), synthetic.map.points.size());
  EXPECT_EQ(map.observations.size(), synthetic.map.observations.size());
  EXPECT_EQ(map.loops.size(), synthetic.map.loops.size());
  ASSERT_EQ(map.groundtruth.size(), map.frames.size());
  for (size_t k = 0; k < map.frames.size(); ++k) {
    const int64_t i = synthetic.map.FrameIndex(map.frames[k].id);
    EXPECT_NEAR(map.frames[k].timestamp, map.groundtruth[k].timestamp, 1e-9);
    const Vec3 c_read = map.frames[k].cam_from_world.Inverse().translation;
    const Vec3 c_orig =
        synthetic.map.frames[i].cam_from_world.Inverse().translation;
    EXPECT_LT((c_read - c_orig).norm(), 1e-9);
  }
}

// The InputError message of applying `overrides` to the tiny preset, or ""
// when they apply.
std::string OverrideError(const std::vector<std::string>& overrides) {
  SceneGeneratorOptions options = PresetOptions("tiny");
  try {
    ApplyOverrides(overrides, "test", &options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SceneGeneratorOptions, RejectsBadInput) {
  // Check() rejections name the field and the rejected value; the
  // distortion's is the camera's and reports the number of coefficients.
  EXPECT_TRUE(NamesFieldAndValue(OverrideError({"path.num_keyframes=1"}),
                                 "num_keyframes", 1));
  EXPECT_TRUE(NamesFieldAndValue(OverrideError({"camera.distortion=[0.1]"}),
                                 "distortion", 1));
  const std::string outside = OverrideError({"path.radii=[5, 5]"});
  EXPECT_NE(outside.find("path.center [0, -1.2], path.radii [5, 5] and "
                         "scene.room_size [6, 6, 3]: need |path.center| + "
                         "path.radii + 0.3 m <= scene.room_size / 2 along x"),
            std::string::npos)
      << outside;
  EXPECT_TRUE(
      NamesField(OverrideError({"path.no_such_key=1"}), "path.no_such_key"));
  EXPECT_THROW(PresetOptions("huge"), InputError);
  for (const std::string& name : PresetNames()) {
    std::string why;
    EXPECT_TRUE(PresetOptions(name).Check(&why)) << name << ": " << why;
  }
}

TEST(SceneGeneratorOptions, CheckRejectionsNameFieldsAndValues) {
  struct Case {
    void (*set)(SceneGeneratorOptions*);
    std::string message;
  };
  const Case cases[] = {
      {[](SceneGeneratorOptions* o) { o->seed = -3; },
       "seed must be >= 0, got -3"},
      {[](SceneGeneratorOptions* o) { o->camera.width = 8; },
       "width must be in [16, 8192], got 8"},
      {[](SceneGeneratorOptions* o) { o->points.num_points = 0; },
       "num_points must be > 0, got 0"},
      {[](SceneGeneratorOptions* o) { o->drift.a_sigma = -0.5; },
       "a_sigma must be >= 0, got -0.5"},
      {[](SceneGeneratorOptions* o) {
         o->scene.room_size = {6.0, 6.0};
       },
       "room_size must be a list of 3 entries (x, y, z), got [6, 6]"},
      {[](SceneGeneratorOptions* o) {
         o->scene.texture.min_wavelength = 3.0;
         o->scene.texture.max_wavelength = 2.0;
       },
       "min_wavelength 3 and max_wavelength 2: need 0 < min_wavelength <= "
       "max_wavelength"},
      {[](SceneGeneratorOptions* o) { o->path.lap_radius_change = 0.3; },
       "lap_radius_change 0.3 and num_laps 2: need lap_radius_change * "
       "num_laps <= 0.5"},
      {[](SceneGeneratorOptions* o) { o->path.height_amplitude = 2.0; },
       "path.height 1.4, path.height_amplitude 2, path.lap_height_change "
       "0.15, path.num_laps 2 and scene.room_size [8, 6, 3]: need the camera "
       "height (path.height +- path.height_amplitude, plus "
       "path.lap_height_change per lap) within [0.3 m, room height - 0.3 m]"},
  };
  for (const Case& c : cases) {
    SceneGeneratorOptions options;
    c.set(&options);
    std::string why;
    EXPECT_FALSE(options.Check(&why)) << c.message;
    EXPECT_EQ(why, c.message);
  }
}

TEST(PointSelection, SpreadsPointsOverTexturedImage) {
  cv::Mat image(120, 160, CV_8UC1);
  cv::randu(image, 0, 255);
  PointSelectionOptions options;
  options.num_points = 100;
  const std::vector<Eigen::Vector2i> points =
      SelectPoints(image, cv::Mat(), options, 7);
  EXPECT_EQ(points.size(), 100u);
  int quadrant[4] = {0, 0, 0, 0};
  for (const Eigen::Vector2i& p : points) {
    EXPECT_GE(p.x(), options.border);
    EXPECT_GE(p.y(), options.border);
    EXPECT_LE(p.x(), image.cols - 1 - options.border);
    EXPECT_LE(p.y(), image.rows - 1 - options.border);
    ++quadrant[(p.x() < image.cols / 2 ? 0 : 1) +
               (p.y() < image.rows / 2 ? 0 : 2)];
  }
  for (int count : quadrant) EXPECT_GT(count, 10);
  // A flat image has no gradient above the threshold.
  EXPECT_TRUE(SelectPoints(cv::Mat(120, 160, CV_8UC1, cv::Scalar(90)),
                           cv::Mat(), options, 7)
                  .empty());
}

// The dpba_synth binary's command line and exit codes.
CommandResult RunSynth(const std::string& args) {
  return RunCommand(std::string("'") + DPBA_BINARY_DIR + "/bin/dpba_synth' " +
                    args);
}

TEST(DpbaSynth, HelpListsEveryOption) {
  const CommandResult run = RunSynth("--help");
  EXPECT_EQ(run.exit_code, 0) << run.output;
  for (const char* text :
       {"--preset", "--seed", "--out", "--set", "--print-options"}) {
    EXPECT_NE(run.output.find(text), std::string::npos) << text;
  }
  for (const std::string& name : PresetNames()) {
    EXPECT_NE(run.output.find(name), std::string::npos) << name;
  }
}

TEST(DpbaSynth, PrintsTheOptionsWithSeedAndOverrides) {
  const CommandResult run = RunSynth(
      "--preset tiny --seed 7 --set path.num_keyframes=12 --print-options");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  SceneGeneratorOptions expected = PresetOptions("tiny");
  ApplyOverrides({"seed=7", "path.num_keyframes=12"}, "test", &expected);
  EXPECT_EQ(run.output, OptionsToYaml(expected));
}

TEST(DpbaSynth, BadCommandLineIsAUsageError) {
  for (const std::string& args :
       {std::string(""), std::string("--preset tiny"),
        std::string("--preset tiny --print-options --seed abc"),
        std::string("--preset tiny --print-options --seed -1"),
        std::string("--preset tiny --print-options --set path.num_keyframes"),
        std::string("--preset tiny --print-options --set path.num_keyframes=1"),
        std::string("--preset tiny --out")}) {
    const CommandResult run = RunSynth(args);
    EXPECT_EQ(run.exit_code, 2) << "args: " << args << "\n" << run.output;
    EXPECT_NE(run.output.find("--help"), std::string::npos) << args;
  }
}

TEST(DpbaSynth, UnknownOptionOrKeyIsAUsageErrorNamingIt) {
  for (const auto& [args, name] :
       std::vector<std::pair<std::string, std::string>>{
           {"--preset tiny --print-options --frobnicate", "--frobnicate"},
           {"--frobnicate", "--frobnicate"},
           {"--preset tiny --print-options --set path.no_such_key=1",
            "path.no_such_key"}}) {
    const CommandResult run = RunSynth(args);
    EXPECT_EQ(run.exit_code, 2) << "args: " << args << "\n" << run.output;
    EXPECT_NE(run.output.find(name), std::string::npos) << run.output;
  }
}

TEST(DpbaSynth, UnknownPresetIsAUsageErrorNamingTheAllowedOnes) {
  const CommandResult run = RunSynth("--preset huge --print-options");
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("huge"), std::string::npos) << run.output;
  for (const std::string& name : PresetNames()) {
    EXPECT_NE(run.output.find(name), std::string::npos) << run.output;
  }
}

TEST(DpbaSynth, UnwritableOutputIsAFailedRun) {
  const ScopedTempDir dir(kTempPrefix);
  const std::string not_a_directory = dir.File("file");
  std::ofstream(not_a_directory) << "x";
  const CommandResult run =
      RunSynth("--preset tiny --set path.num_keyframes=2 --out '" +
               not_a_directory + "/map'");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("dpba_synth: error: " + not_a_directory),
            std::string::npos)
      << run.output;
}

}  // namespace
}  // namespace synth
}  // namespace dpba
