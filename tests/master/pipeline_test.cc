#include "master/pipeline.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/geometry/image.h"
#include "common/map/map.h"
#include "common/map/map_io.h"
#include "common/map/trajectory.h"
#include "common/stages/augmentation.h"
#include "common/stages/pgo.h"
#include "common/synth/scene_generator.h"
#include "tests/support/temp_dir.h"
#include "tests/support/tiny_scene.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

// points.ply stores positions as float: their rounding (2^-24 relative)
// and the map's text round trip, relative to max(1 m, |position|).
constexpr double kPlyPositionRelTol = 1e-6;

struct PlyVertex {
  Vec3 position;
  std::array<uint8_t, 3> colour;
};

// The vertices of a binary little-endian PLY whose only element is
// "vertex" with the properties float x, y, z and uchar red, green, blue.
void ReadPointsPly(const fs::path& path, std::vector<PlyVertex>* vertices) {
  std::ifstream file(path, std::ios::binary);
  ASSERT_TRUE(file) << path;
  const std::string bytes(std::istreambuf_iterator<char>(file), {});
  const std::string kEnd = "end_header\n";
  const size_t end = bytes.find(kEnd);
  ASSERT_NE(end, std::string::npos) << "no end_header in " << path;
  std::istringstream header(bytes.substr(0, end));
  std::string line;
  ASSERT_TRUE(std::getline(header, line));
  ASSERT_EQ(line, "ply");
  ASSERT_TRUE(std::getline(header, line));
  ASSERT_EQ(line, "format binary_little_endian 1.0");
  int64_t count = -1;
  std::vector<std::string> properties;
  while (std::getline(header, line)) {
    if (line.rfind("comment", 0) == 0) continue;
    if (line.rfind("element ", 0) == 0) {
      ASSERT_EQ(count, -1) << "a second element: " << line;
      std::istringstream words(line.substr(8));
      std::string name;
      ASSERT_TRUE(words >> name >> count) << line;
      ASSERT_EQ(name, "vertex");
      ASSERT_GE(count, 0);
    } else {
      properties.push_back(line);
    }
  }
  ASSERT_EQ(properties, (std::vector<std::string>{
                            "property float x", "property float y",
                            "property float z", "property uchar red",
                            "property uchar green", "property uchar blue"}));
  constexpr size_t kVertexBytes = 3 * 4 + 3;
  const size_t body = end + kEnd.size();
  ASSERT_EQ(bytes.size() - body, static_cast<size_t>(count) * kVertexBytes);
  vertices->clear();
  for (int64_t n = 0; n < count; ++n) {
    const auto* v = reinterpret_cast<const uint8_t*>(bytes.data() + body +
                                                     n * kVertexBytes);
    PlyVertex vertex;
    for (int k = 0; k < 3; ++k) {
      const uint32_t bits = uint32_t{v[4 * k]} | uint32_t{v[4 * k + 1]} << 8 |
                            uint32_t{v[4 * k + 2]} << 16 |
                            uint32_t{v[4 * k + 3]} << 24;
      float value;
      std::memcpy(&value, &bits, sizeof(value));
      vertex.position[k] = value;
      vertex.colour[k] = v[12 + k];
    }
    vertices->push_back(vertex);
  }
}

// The tiny scene with drift used by these tests.
constexpr int64_t kSeed = 2;

synth::SyntheticMap TinyDriftScene() {
  return synth::GenerateSyntheticMap(test_support::TinySceneOptions(kSeed));
}

class PipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // CTest runs each test in its own process, possibly in parallel.
    dir_ = new test_support::ScopedTempDir("dpba_pipeline_test");
    synth::WriteSyntheticMap(TinyDriftScene(), dir_->File("map"));
    config_ = new RunConfig;
    config_->map = dir_->File("map");
    config_->output = dir_->File("out");
    fs::create_directories(config_->output);
    Map map = ReadMap(config_->map);
    report_ = new RunReport;
    RunPipeline(*config_, config_->output, /*num_workers=*/0, &map, report_);
  }
  static void TearDownTestSuite() {
    delete report_;
    delete config_;
    delete dir_;
  }

  static const StageReport& Stage(const std::string& name) {
    for (const StageReport& stage : report_->stages) {
      if (stage.name == name) return stage;
    }
    ADD_FAILURE() << "no stage " << name;
    return report_->stages.front();
  }

  static double Figure(const StageReport& stage, const std::string& name) {
    for (const auto& [key, value] : stage.figures) {
      if (key == name) return value;
    }
    ADD_FAILURE() << "stage " << stage.name << " has no figure " << name;
    return 0.0;
  }

  static test_support::ScopedTempDir* dir_;
  static RunConfig* config_;
  static RunReport* report_;
};

test_support::ScopedTempDir* PipelineTest::dir_ = nullptr;
RunConfig* PipelineTest::config_ = nullptr;
RunReport* PipelineTest::report_ = nullptr;

TEST_F(PipelineTest, RunsEveryStageInOrder) {
  std::vector<std::string> names;
  for (const StageReport& stage : report_->stages) names.push_back(stage.name);
  EXPECT_EQ(names, (std::vector<std::string>{"init", "pgo", "augment", "pba"}));
  for (const StageReport& stage : report_->stages) {
    EXPECT_TRUE(stage.ran) << stage.name << ": " << stage.skipped_reason;
  }
}

TEST_F(PipelineTest, PgoReducesInitAteAndPbaReducesPgoAte) {
  const StageReport& init = Stage("init");
  const StageReport& pgo = Stage("pgo");
  const StageReport& pba = Stage("pba");
  ASSERT_TRUE(init.ate && pgo.ate && pba.ate);
  EXPECT_LT(pgo.ate->rmse, init.ate->rmse);
  EXPECT_LT(pba.ate->rmse, pgo.ate->rmse);
  EXPECT_LT(Figure(pba, "final_cost"), Figure(pba, "initial_cost"));
}

TEST_F(PipelineTest, AugmentationAddsObservations) {
  const StageReport& augment = Stage("augment");
  EXPECT_GT(Figure(augment, "observations_added"), 0.0);
  EXPECT_GT(Figure(augment, "candidate_pairs"), 0.0);
}

TEST_F(PipelineTest, WritesTrajectoriesPointsConvergenceAndRefinedMap) {
  const fs::path out = config_->output;
  const Map input = ReadMap(config_->map);
  for (const char* stage : {"init", "pgo", "pba"}) {
    const std::vector<TimedPose> trajectory =
        ReadTum((out / (std::string("trajectory_") + stage + ".tum")).string());
    EXPECT_EQ(trajectory.size(), input.frames.size()) << stage;
  }

  // points.ply: the refined map's points in world coordinates, in map
  // order, each in the grey level of its host pixel.
  const Map refined = ReadMap((out / "map").string());
  std::vector<Vec3> expected;
  std::vector<uint8_t> expected_grey;
  for (const Point& point : refined.points) {
    Vec3 point_world;
    if (PointInWorld(refined, point, &point_world)) {
      expected.push_back(point_world);
      const Image host = LoadImage(refined.directory + "/" +
                                   refined.FrameById(point.host).image);
      expected_grey.push_back(static_cast<uint8_t>(std::lround(
          host.InterpolateIntensity(point.uv_host.x(), point.uv_host.y(),
                                    ImageInterpolation::kBilinear))));
    }
  }
  EXPECT_EQ(expected.size(), refined.points.size());
  std::vector<PlyVertex> vertices;
  ASSERT_NO_FATAL_FAILURE(ReadPointsPly(out / "points.ply", &vertices));
  ASSERT_EQ(vertices.size(), expected.size());
  for (size_t n = 0; n < vertices.size(); ++n) {
    const double tol = kPlyPositionRelTol * std::max(1.0, expected[n].norm());
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(vertices[n].position[k], expected[n][k], tol)
          << "vertex " << n << " coordinate " << k;
    }
    EXPECT_EQ(vertices[n].colour,
              (std::array<uint8_t, 3>{expected_grey[n], expected_grey[n],
                                      expected_grey[n]}))
        << "vertex " << n;
  }

  std::ifstream convergence(out / "convergence.csv");
  std::string line;
  int rows = -1;  // the header
  while (std::getline(convergence, line)) ++rows;
  EXPECT_EQ(rows, Figure(Stage("pba"), "iterations") + 1);

  EXPECT_EQ(refined.frames.size(), input.frames.size());
  EXPECT_EQ(refined.points.size(), input.points.size());
  EXPECT_EQ(refined.observations.size(),
            input.observations.size() +
                Figure(Stage("augment"), "observations_added"));
  EXPECT_EQ(refined.groundtruth.size(), input.groundtruth.size());
}

// Augmentation on the tiny scene after PGO, checked against the rules of
// sec. 3.2 with the poses it ran on.
// The central pipeline (pgo, augment, pba) with the native solver and with
// Ceres from the same map: final pba cost within 0.05 % and ATE within 3 %.
// Both run the projected line search; their paths part at round-off (the
// native solver sums in another order) and stop at different points of a
// flat valley: on `small` the native solver ends 0.005 % lower in cost
// (11330279 against 11330826) at 1.8 % more ATE (1.432 against 1.406 mm).
constexpr double kSolverFinalCostRelTol = 5e-4;
constexpr double kSolverAteRelTol = 3e-2;

class PipelineSolvers : public ::testing::TestWithParam<std::string> {};

TEST_P(PipelineSolvers, NativeAndCeresReachTheSameResult) {
  synth::SceneGeneratorOptions generator =
      GetParam() == "tiny" ? test_support::TinySceneOptions(kSeed)
                           : synth::PresetOptions(GetParam());
  const test_support::ScopedTempDir dir("dpba_pipeline_solvers_test");
  synth::WriteSyntheticMap(synth::GenerateSyntheticMap(generator),
                           dir.File("map"));
  double final_cost[2];
  double ate[2];
  int k = 0;
  for (PhotometricSolver solver :
       {PhotometricSolver::kNative, PhotometricSolver::kCeres}) {
    RunConfig config;
    config.map = dir.File("map");
    config.output = dir.File("out_" + ToString(solver));
    config.pba.lm.solver = solver;
    fs::create_directories(config.output);
    Map map = ReadMap(config.map);
    RunReport report;
    RunPipeline(config, config.output, /*num_workers=*/0, &map, &report);
    const StageReport& pba = report.stages.back();
    ASSERT_EQ(pba.name, "pba");
    ASSERT_TRUE(pba.ate);
    ate[k] = pba.ate->rmse;
    for (const auto& [name, value] : pba.figures) {
      if (name == "final_cost") final_cost[k] = value;
    }
    ++k;
  }
  RecordProperty(
      "native_ceres_final_cost",
      std::to_string(final_cost[0]) + "/" + std::to_string(final_cost[1]));
  RecordProperty("native_ceres_ate_m",
                 std::to_string(ate[0]) + "/" + std::to_string(ate[1]));
  EXPECT_NEAR(final_cost[0], final_cost[1],
              kSolverFinalCostRelTol * final_cost[1]);
  EXPECT_NEAR(ate[0], ate[1], kSolverAteRelTol * ate[1]);
}

INSTANTIATE_TEST_SUITE_P(TinyAndSmall, PipelineSolvers,
                         ::testing::Values("tiny", "small"));

TEST(PipelineAugmentation, AddsOnlyAcrossLoopCandidatesWithinMarginAndScale) {
  synth::SyntheticMap synthetic = TinyDriftScene();
  Map& map = synthetic.map;
  map.RebuildIndex();
  ASSERT_TRUE(RunPoseGraphOptimization(PgoOptions{}, &map).ran);
  const std::vector<std::pair<FrameId, FrameId>> candidates =
      AugmentationCandidatePairs(map);
  const std::set<std::pair<FrameId, FrameId>> candidate_set(candidates.begin(),
                                                            candidates.end());
  const size_t before = map.observations.size();
  const AugmentationOptions options;
  const AugmentationResult result = AugmentMap(options, &map);
  ASSERT_GT(result.num_added, 0);
  ASSERT_EQ(map.observations.size(), before + result.num_added);
  for (size_t k = before; k < map.observations.size(); ++k) {
    const Observation& observation = map.observations[k];
    const Point& point = map.points[map.PointIndex(observation.point)];
    EXPECT_TRUE(
        candidate_set.count({std::min(point.host, observation.target),
                             std::max(point.host, observation.target)}));
    const Frame& host = map.frames[map.FrameIndex(point.host)];
    const Frame& target = map.frames[map.FrameIndex(observation.target)];
    Vec3 bearing_host;
    ASSERT_TRUE(map.camera.Unproject(point.uv_host, &bearing_host));
    const Vec3 point_host = bearing_host / point.inv_dist_host;
    const Vec3 point_target =
        target.cam_from_world * (host.cam_from_world.Inverse() * point_host);
    Vec2 uv_target;
    ASSERT_TRUE(map.camera.Project(point_target, &uv_target));
    EXPECT_TRUE(map.camera.IsInImage(uv_target, options.margin_px));
    const double relative_scale = point_host.norm() / point_target.norm();
    EXPECT_GT(relative_scale, options.min_relative_scale);
    EXPECT_LT(relative_scale, options.max_relative_scale);
  }
}

}  // namespace
}  // namespace dpba
