// WriteMap and ReadMap round trips, atomic replacement, and the Map index.
#include "common/map/map_io.h"

#include <filesystem>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/util/error.h"
#include "tests/common/map_io_test_util.h"
#include "tests/support/cameras.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;
using map_io_test::Entries;
using map_io_test::kHeight;
using map_io_test::kWidth;
using map_io_test::PatternImage;
using map_io_test::ReadText;
using map_io_test::WriteText;
using test_support::ScopedTempDir;

constexpr char kTempPrefix[] = "dpba_map_io_test";

constexpr double kPoseTolerance = 1e-12;

// A 64x48 camera for the small pattern images (test_support::MakeCamera is
// 752x480), with distortion values that do not print exactly.
Camera MakeSmallCamera(CameraModel model) {
  const std::vector<double> distortion =
      model == CameraModel::kPinhole ? std::vector<double>{}
      : model == CameraModel::kRadTan
          ? std::vector<double>{-0.2834, 0.074, 0.00019, 1.76e-05}
          : std::vector<double>{0.01, -0.003, 1e-3 / 3, 0.1};
  return Camera(model, kWidth, kHeight, {45.8654, 45.7296, 31.7215, 23.8375},
                distortion);
}

// Sparse, unordered ids; frame 5's image sits in a subfolder. Enough random
// rotations that some are unit only to within rounding.
Map MakeMap(CameraModel model) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto random_pose = [&] {
    return SE3(Quat(normal(rng), normal(rng), normal(rng), normal(rng)),
               Vec3(normal(rng), normal(rng), 100 * normal(rng)));
  };
  Map map;
  map.camera = MakeSmallCamera(model);
  std::vector<std::pair<FrameId, double>> frames = {
      {7, 100.25}, {2, 100.0}, {11, 1403715280.562143087}, {5, 0.1}};
  for (FrameId id = 20; id < 40; ++id) frames.emplace_back(id, 200.0 + id);
  for (const auto& [id, timestamp] : frames) {
    const std::string folder = id == 5 ? "images/sub/" : "images/";
    map.frames.push_back({id, timestamp, folder + std::to_string(id) + ".png",
                          random_pose(), 0.1 * normal(rng), normal(rng)});
  }
  map.points = {{100, 7, Vec2(0, 0), 0.4172},
                {3, 2, Vec2(kWidth - 1, kHeight - 1), 1.0 / 3},
                {42, 11, Vec2(31.25, 17.0625), 2.5},
                {8, 5, Vec2(1e-3, 40.1), 1e-5}};
  map.observations = {{100, 2}, {100, 11}, {3, 7}, {42, 5}, {8, 7}, {8, 2}};
  map.loops = {
      {7, 11, Sim3(Quat(0.99996, 0, 0, 0.0087), Vec3(0.03, -0.01, 0.2), 1.02)},
      {2, 5, std::nullopt}};
  map.groundtruth = {{100.0, random_pose()}, {100.25, random_pose()}};
  map.RebuildIndex();
  return map;
}

std::vector<cv::Mat> MakeImages(const Map& map) {
  std::vector<cv::Mat> images;
  for (size_t i = 0; i < map.frames.size(); ++i) {
    images.push_back(PatternImage(static_cast<int>(i)));
  }
  return images;
}

// The rotation survives a write and a read exactly; the translation is
// rotated on the way and keeps kPoseTolerance.
void ExpectSamePose(const SE3& expected, const SE3& actual) {
  EXPECT_LT((expected.translation - actual.translation).norm(), kPoseTolerance);
  EXPECT_EQ(expected.rotation.coeffs(), actual.rotation.coeffs());
}

void ExpectSameMap(const Map& expected, const Map& actual) {
  EXPECT_EQ(actual.camera.model(), expected.camera.model());
  EXPECT_EQ(actual.camera.width(), expected.camera.width());
  EXPECT_EQ(actual.camera.height(), expected.camera.height());
  EXPECT_EQ(actual.camera.intrinsics(), expected.camera.intrinsics());
  EXPECT_EQ(actual.camera.distortion(), expected.camera.distortion());
  ASSERT_EQ(actual.frames.size(), expected.frames.size());
  for (size_t i = 0; i < expected.frames.size(); ++i) {
    const Frame& e = expected.frames[i];
    const Frame& a = actual.frames[i];
    EXPECT_EQ(a.id, e.id);
    EXPECT_EQ(a.timestamp, e.timestamp);
    EXPECT_EQ(a.image, e.image);
    ExpectSamePose(e.cam_from_world, a.cam_from_world);
    EXPECT_EQ(a.a, e.a);
    EXPECT_EQ(a.b, e.b);
  }
  ASSERT_EQ(actual.points.size(), expected.points.size());
  for (size_t i = 0; i < expected.points.size(); ++i) {
    EXPECT_EQ(actual.points[i].id, expected.points[i].id);
    EXPECT_EQ(actual.points[i].host, expected.points[i].host);
    EXPECT_EQ(actual.points[i].uv_host, expected.points[i].uv_host);
    EXPECT_EQ(actual.points[i].inv_dist_host, expected.points[i].inv_dist_host);
  }
  ASSERT_EQ(actual.observations.size(), expected.observations.size());
  for (size_t i = 0; i < expected.observations.size(); ++i) {
    EXPECT_EQ(actual.observations[i].point, expected.observations[i].point);
    EXPECT_EQ(actual.observations[i].target, expected.observations[i].target);
  }
  ASSERT_EQ(actual.loops.size(), expected.loops.size());
  for (size_t i = 0; i < expected.loops.size(); ++i) {
    const LoopEdge& e = expected.loops[i];
    const LoopEdge& a = actual.loops[i];
    EXPECT_EQ(a.a, e.a);
    EXPECT_EQ(a.b, e.b);
    ASSERT_EQ(a.a_from_b.has_value(), e.a_from_b.has_value());
    if (e.a_from_b) {
      EXPECT_EQ(a.a_from_b->rotation.coeffs(), e.a_from_b->rotation.coeffs());
      EXPECT_EQ(a.a_from_b->translation, e.a_from_b->translation);
      EXPECT_EQ(a.a_from_b->scale, e.a_from_b->scale);
    }
  }
  ASSERT_EQ(actual.groundtruth.size(), expected.groundtruth.size());
  for (size_t i = 0; i < expected.groundtruth.size(); ++i) {
    const TimedPose& e = expected.groundtruth[i];
    const TimedPose& a = actual.groundtruth[i];
    EXPECT_EQ(a.timestamp, e.timestamp);
    EXPECT_EQ(a.world_from_cam.rotation.coeffs(),
              e.world_from_cam.rotation.coeffs());
    EXPECT_EQ(a.world_from_cam.translation, e.world_from_cam.translation);
  }
}

// Every file of the two map directories, byte for byte, except that the
// frame translations (columns tx, ty, tz of frames.csv) are compared as
// numbers: they pass through a rotation on each read and write, which
// changes their last bits.
void ExpectSameFiles(const fs::path& a, const fs::path& b) {
  std::set<std::string> files_a, files_b;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    files_a.insert(fs::relative(entry.path(), a).string());
  }
  for (const auto& entry : fs::recursive_directory_iterator(b)) {
    files_b.insert(fs::relative(entry.path(), b).string());
  }
  ASSERT_EQ(files_a, files_b);
  for (const std::string& name : files_a) {
    if (fs::is_directory(a / name) || name == "frames.csv") continue;
    EXPECT_EQ(ReadText(a / name), ReadText(b / name)) << name;
  }
  std::istringstream lines_a(ReadText(a / "frames.csv"));
  std::istringstream lines_b(ReadText(b / "frames.csv"));
  std::string line_a, line_b;
  for (int line = 1; std::getline(lines_a, line_a); ++line) {
    ASSERT_TRUE(std::getline(lines_b, line_b));
    std::istringstream fields_a(line_a), fields_b(line_b);
    std::string field_a, field_b;
    for (int col = 0; std::getline(fields_a, field_a, ','); ++col) {
      ASSERT_TRUE(std::getline(fields_b, field_b, ','));
      if (line > 1 && col >= 3 && col <= 5) {
        EXPECT_NEAR(std::stod(field_a), std::stod(field_b), kPoseTolerance);
      } else {
        EXPECT_EQ(field_a, field_b) << line_a;
      }
    }
  }
}

class MapIoRoundTrip : public testing::TestWithParam<CameraModel> {};

TEST_P(MapIoRoundTrip, ReadsBackWhatItWrote) {
  const ScopedTempDir dir(kTempPrefix);
  const Map map = MakeMap(GetParam());
  const std::vector<cv::Mat> images = MakeImages(map);
  WriteMap(map, dir.File("a"), &images);
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"a"});

  const Map read = ReadMap(dir.File("a"));
  EXPECT_EQ(read.directory, dir.File("a"));
  ExpectSameMap(map, read);
  for (size_t i = 0; i < map.frames.size(); ++i) {
    const cv::Mat image =
        cv::imread(dir.File("a/" + map.frames[i].image), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(image.type(), images[i].type());
    EXPECT_EQ(cv::norm(image, images[i], cv::NORM_INF), 0.0);
  }
  EXPECT_EQ(read.FrameIndex(11), 2);
  EXPECT_EQ(read.PointIndex(8), 3);

  // Without images, the writer links them from read.directory.
  WriteMap(read, dir.File("b"));
  ExpectSameFiles(dir.path() / "a", dir.path() / "b");
  ExpectSameMap(map, ReadMap(dir.File("b")));
}

INSTANTIATE_TEST_SUITE_P(AllModels, MapIoRoundTrip,
                         testing::ValuesIn(test_support::kCameraModels),
                         [](const testing::TestParamInfo<CameraModel>& info) {
                           return ToString(info.param);
                         });

TEST(MapIo, WritesOptionalFilesOnlyWhenNonEmpty) {
  const ScopedTempDir dir(kTempPrefix);
  Map map = MakeMap(CameraModel::kPinhole);
  map.loops.clear();
  map.groundtruth.clear();
  const std::vector<cv::Mat> images = MakeImages(map);
  WriteMap(map, dir.File("map"), &images);
  EXPECT_FALSE(fs::exists(dir.path() / "map/loops.csv"));
  EXPECT_FALSE(fs::exists(dir.path() / "map/groundtruth.tum"));
  EXPECT_EQ(ReadText(dir.File("map/map.yaml")).find("loops"),
            std::string::npos);
  ExpectSameMap(map, ReadMap(dir.File("map")));
}

TEST(WriteMap, ReplacesAnExistingMap) {
  const ScopedTempDir dir(kTempPrefix);
  const Map old_map = MakeMap(CameraModel::kRadTan);
  const std::vector<cv::Mat> images = MakeImages(old_map);
  WriteMap(old_map, dir.File("map"), &images);

  Map new_map = MakeMap(CameraModel::kPinhole);
  new_map.loops.clear();
  new_map.groundtruth.clear();
  new_map.frames[0].image = "other/7.png";
  WriteMap(new_map, dir.File("map"), &images);

  ExpectSameMap(new_map, ReadMap(dir.File("map")));
  EXPECT_FALSE(fs::exists(dir.path() / "map/loops.csv"));
  EXPECT_FALSE(fs::exists(dir.path() / "map/images/7.png"));
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"map"});
}

TEST(WriteMap, FailedWriteKeepsTheOldMap) {
  const ScopedTempDir dir(kTempPrefix);
  const Map old_map = MakeMap(CameraModel::kKannalaBrandt);
  const std::vector<cv::Mat> images = MakeImages(old_map);
  WriteMap(old_map, dir.File("map"), &images);

  Map new_map = old_map;
  new_map.points.pop_back();
  new_map.directory = dir.File("nowhere");  // no images to link from
  try {
    WriteMap(new_map, dir.File("map"));
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos)
        << e.what();
  }
  ExpectSameMap(old_map, ReadMap(dir.File("map")));
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"map"});
}

TEST(WriteMap, FailedWriteLeavesNothingBehind) {
  const ScopedTempDir dir(kTempPrefix);
  Map map = MakeMap(CameraModel::kPinhole);
  map.directory = dir.File("nowhere");
  EXPECT_THROW(WriteMap(map, dir.File("map")), InputError);
  EXPECT_TRUE(Entries(dir.path()).empty());
}

TEST(WriteMap, RefusesToReplaceADirectoryThatIsNotAMap) {
  const ScopedTempDir dir(kTempPrefix);
  WriteText(dir.path() / "data/notes.txt", "keep me");
  const Map map = MakeMap(CameraModel::kPinhole);
  const std::vector<cv::Mat> images = MakeImages(map);
  EXPECT_THROW(WriteMap(map, dir.File("data"), &images), InputError);
  EXPECT_EQ(ReadText(dir.path() / "data/notes.txt"), "keep me");
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"data"});
}

TEST(WriteMap, RewritesAMapInPlace) {
  const ScopedTempDir dir(kTempPrefix);
  const Map map = MakeMap(CameraModel::kRadTan);
  const std::vector<cv::Mat> images = MakeImages(map);
  WriteMap(map, dir.File("map"), &images);
  Map read = ReadMap(dir.File("map"));
  read.frames[1].a = 0.5;
  WriteMap(read, dir.File("map"));  // links the images from the map itself
  const Map reread = ReadMap(dir.File("map"));
  EXPECT_EQ(reread.frames[1].a, 0.5);
  ExpectSameMap(read, reread);
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"map"});
}

TEST(WriteMap, CreatesMissingParentsAndAcceptsATrailingSlash) {
  const ScopedTempDir dir(kTempPrefix);
  const Map map = MakeMap(CameraModel::kPinhole);
  const std::vector<cv::Mat> images = MakeImages(map);
  WriteMap(map, dir.File("out/run/map/"), &images);
  ExpectSameMap(map, ReadMap(dir.File("out/run/map")));
  EXPECT_EQ(Entries(dir.path() / "out/run"), std::set<std::string>{"map"});
}

TEST(Map, IndexFindsIdsAndMissesOthers) {
  const Map map = MakeMap(CameraModel::kPinhole);
  EXPECT_EQ(map.FrameIndex(7), 0);
  EXPECT_EQ(map.FrameIndex(5), 3);
  EXPECT_EQ(map.FrameIndex(100), -1);
  EXPECT_EQ(map.PointIndex(100), 0);
  EXPECT_EQ(map.PointIndex(42), 2);
  EXPECT_EQ(map.PointIndex(7), -1);
}

TEST(Map, RebuildIndexRejectsDuplicateIds) {
  Map map = MakeMap(CameraModel::kPinhole);
  map.frames[1].id = map.frames[0].id;
  EXPECT_THROW(map.RebuildIndex(), std::invalid_argument);
}

TEST(Map, FrameTrajectoryIsSortedAndCameraToWorld) {
  const Map map = MakeMap(CameraModel::kPinhole);
  const std::vector<TimedPose> trajectory = FrameTrajectory(map);
  ASSERT_EQ(trajectory.size(), map.frames.size());
  std::vector<size_t> order = {3, 1, 0};  // by timestamp
  for (size_t i = 4; i < map.frames.size(); ++i) order.push_back(i);
  order.push_back(2);
  for (size_t i = 0; i < order.size(); ++i) {
    const Frame& frame = map.frames[order[i]];
    EXPECT_EQ(trajectory[i].timestamp, frame.timestamp);
    const Vec3 centre = frame.cam_from_world.Inverse().translation;
    EXPECT_LT((trajectory[i].world_from_cam.translation - centre).norm(),
              kPoseTolerance);
    EXPECT_LT((frame.cam_from_world * centre).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace dpba
