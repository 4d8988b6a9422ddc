#include "common/map_io.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "tests/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

constexpr double kPoseTolerance = 1e-12;
constexpr int kWidth = 64;
constexpr int kHeight = 48;

class TempDir : public ScopedTempDir {
 public:
  TempDir() : ScopedTempDir("dpba_map_io_test") {}
  std::string operator/(const std::string& name) const { return File(name); }
};

std::string ReadText(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(file), {});
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::set<std::string> Entries(const fs::path& directory) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(directory)) {
    names.insert(entry.path().filename().string());
  }
  return names;
}

cv::Mat PatternImage(int seed, int type = CV_8UC1, int width = kWidth,
                     int height = kHeight) {
  cv::Mat image(height, width, type);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(200 + seed));
  return image;
}

Camera MakeCamera(CameraModel model) {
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
  map.camera = MakeCamera(model);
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
  map.loops = {{7, 11, Sim3(Quat(0.99996, 0, 0, 0.0087),
                            Vec3(0.03, -0.01, 0.2), 1.02)},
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
  TempDir dir;
  const Map map = MakeMap(GetParam());
  const std::vector<cv::Mat> images = MakeImages(map);
  WriteMap(map, dir / "a", &images);
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"a"});

  const Map read = ReadMap(dir / "a");
  EXPECT_EQ(read.directory, dir / "a");
  ExpectSameMap(map, read);
  for (size_t i = 0; i < map.frames.size(); ++i) {
    const cv::Mat image =
        cv::imread(dir / ("a/" + map.frames[i].image), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(image.type(), images[i].type());
    EXPECT_EQ(cv::norm(image, images[i], cv::NORM_INF), 0.0);
  }
  EXPECT_EQ(read.FrameIndex(11), 2);
  EXPECT_EQ(read.PointIndex(8), 3);

  // Without images, the writer links them from read.directory.
  WriteMap(read, dir / "b");
  ExpectSameFiles(dir.path() / "a", dir.path() / "b");
  ExpectSameMap(map, ReadMap(dir / "b"));
}

INSTANTIATE_TEST_SUITE_P(AllModels, MapIoRoundTrip,
                         testing::Values(CameraModel::kPinhole,
                                         CameraModel::kRadTan,
                                         CameraModel::kKannalaBrandt),
                         [](const testing::TestParamInfo<CameraModel>& info) {
                           return ToString(info.param);
                         });

TEST(MapIo, WritesOptionalFilesOnlyWhenNonEmpty) {
  TempDir dir;
  Map map = MakeMap(CameraModel::kPinhole);
  map.loops.clear();
  map.groundtruth.clear();
  const std::vector<cv::Mat> images = MakeImages(map);
  WriteMap(map, dir / "map", &images);
  EXPECT_FALSE(fs::exists(dir.path() / "map/loops.csv"));
  EXPECT_FALSE(fs::exists(dir.path() / "map/groundtruth.tum"));
  EXPECT_EQ(ReadText(dir / "map/map.yaml").find("loops"), std::string::npos);
  ExpectSameMap(map, ReadMap(dir / "map"));
}

// A hand-written map (radtan, 64x48) that the malformed cases below edit.
// Line numbers are 1-based, as in the error messages.
void WriteBaseMap(const fs::path& dir) {
  WriteText(dir / "map.yaml",
            "format: dpba-map\n"                              // 1
            "version: 1\n"                                    // 2
            "camera:\n"                                       // 3
            "  model: radtan\n"                               // 4
            "  width: 64\n"                                   // 5
            "  height: 48\n"                                  // 6
            "  intrinsics: [50.0, 51.0, 31.5, 23.5]\n"        // 7
            "  distortion: [-0.1, 0.01, 0.001, -0.002]\n"     // 8
            "frames: frames.csv\n"                            // 9
            "points: points.csv\n"                            // 10
            "observations: observations.csv\n"                // 11
            "loops: loops.csv\n"                              // 12
            "groundtruth: groundtruth.tum\n");                // 13
  WriteText(dir / "frames.csv",
            "id,timestamp,image,tx,ty,tz,qx,qy,qz,qw,a,b\n"
            "4,10.0,images/4.png,0,0,0,0,0,0,1,0,0\n"
            "1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,2\n"
            "9,11.0,images/9.png,0.2,0,0.05,0,0,0,1,0,0\n");
  WriteText(dir / "points.csv",
            "id,host,u,v,inv_dist\n"
            "10,4,20,15,0.5\n"
            "3,1,40.5,30,0.25\n"
            "7,9,0,47,1.0\n");
  WriteText(dir / "observations.csv",
            "point,target\n"
            "10,1\n"
            "10,9\n"
            "3,4\n"
            "7,1\n");
  WriteText(dir / "loops.csv",
            "a,b,tx,ty,tz,qx,qy,qz,qw,s\n"
            "4,9,0.2,0,0.05,0,0,0,1,1.02\n"
            "1,9,,,,,,,,\n");
  WriteText(dir / "groundtruth.tum",
            "# timestamp tx ty tz qx qy qz qw\n"
            "10.0 0 0 0 0 0 0 1\n"
            "10.5 0.1 0 0 0 0 0 1\n");
  for (int id : {4, 1, 9}) {
    fs::create_directories(dir / "images");
    cv::imwrite((dir / "images" / (std::to_string(id) + ".png")).string(),
                PatternImage(id));
  }
}

// Replaces line `line` of `path` (appends when past the end).
void ReplaceLine(const fs::path& path, int line, const std::string& text) {
  std::istringstream stream(ReadText(path));
  std::vector<std::string> lines;
  for (std::string l; std::getline(stream, l);) lines.push_back(l);
  if (line <= static_cast<int>(lines.size())) {
    lines[line - 1] = text;
  } else {
    lines.push_back(text);
  }
  std::string joined;
  for (const std::string& l : lines) joined += l + "\n";
  WriteText(path, joined);
}

// Expects ReadMap(dir) to throw an InputError naming `file:line:` and, when
// `field` is not empty, the field.
void ExpectReadError(const fs::path& dir, const std::string& file, int line,
                     const std::string& field) {
  try {
    ReadMap(dir.string());
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file + ":" + std::to_string(line) + ":"),
              std::string::npos)
        << what;
    if (!field.empty()) {
      EXPECT_NE(what.find("field '" + field + "'"), std::string::npos) << what;
    }
  }
}

TEST(MapIo, ReadsTheBaseMap) {
  TempDir dir;
  WriteBaseMap(dir.path());
  const Map map = ReadMap(dir.path().string());
  EXPECT_EQ(map.camera.model(), CameraModel::kRadTan);
  ASSERT_EQ(map.frames.size(), 3u);
  EXPECT_EQ(map.frames[1].id, 1);
  // The file holds world_from_cam: a rotation of 2 asin(0.6) about x.
  const SE3 world_from_cam = map.frames[1].cam_from_world.Inverse();
  EXPECT_LT((world_from_cam.translation - Vec3(0.1, 0, 0)).norm(), 1e-15);
  EXPECT_LT(world_from_cam.rotation.angularDistance(Quat(0.8, 0.6, 0, 0)),
            1e-15);
  EXPECT_EQ(map.points.size(), 3u);
  EXPECT_EQ(map.observations.size(), 4u);
  ASSERT_EQ(map.loops.size(), 2u);
  EXPECT_EQ(map.loops[0].a_from_b->scale, 1.02);
  EXPECT_FALSE(map.loops[1].a_from_b.has_value());
  EXPECT_EQ(map.groundtruth.size(), 2u);
}

TEST(MapIo, ToleratesCarriageReturnsBlankLinesAndSpaces) {
  TempDir dir;
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "observations.csv",
            "point,target\r\n10, 1\r\n\r\n10,9\r\n  \n3,4\r\n7,1");
  EXPECT_EQ(ReadMap(dir.path().string()).observations.size(), 4u);
}

TEST(MapIo, AcceptsLoopsWithOnlyIds) {
  TempDir dir;
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "loops.csv", "a,b\n4,9\n1,9\n");
  const Map map = ReadMap(dir.path().string());
  ASSERT_EQ(map.loops.size(), 2u);
  EXPECT_FALSE(map.loops[0].a_from_b.has_value());
}

TEST(MapIo, AcceptsColourAnd16BitImages) {
  TempDir dir;
  WriteBaseMap(dir.path());
  cv::imwrite(dir / "images/4.png", PatternImage(4, CV_8UC3));
  cv::imwrite(dir / "images/1.png", PatternImage(1, CV_16UC1));
  EXPECT_EQ(ReadMap(dir.path().string()).frames.size(), 3u);
}

TEST(MapIo, SkipsImagesWhenNotChecked) {
  TempDir dir;
  WriteBaseMap(dir.path());
  fs::remove(dir.path() / "images/9.png");
  MapReadOptions options;
  options.check_images = false;
  EXPECT_EQ(ReadMap(dir.path().string(), options).frames.size(), 3u);
  ExpectReadError(dir.path(), "frames.csv", 4, "image");
}

TEST(MapIo, MissingDirectoryThrows) {
  TempDir dir;
  try {
    ReadMap(dir / "nowhere");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos);
  }
}

TEST(MapIo, MissingMapYamlThrows) {
  TempDir dir;
  WriteBaseMap(dir.path());
  fs::remove(dir.path() / "map.yaml");
  try {
    ReadMap(dir.path().string());
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("map.yaml"), std::string::npos);
  }
}

TEST(MapIo, MissingCsvFileNamesTheKeyThatNamesIt) {
  TempDir dir;
  WriteBaseMap(dir.path());
  fs::remove(dir.path() / "observations.csv");
  ExpectReadError(dir.path(), "map.yaml", 11, "observations");
}

TEST(MapIo, YamlSyntaxErrorThrows) {
  TempDir dir;
  WriteBaseMap(dir.path());
  ReplaceLine(dir.path() / "map.yaml", 7, "  intrinsics: [50.0, 51.0");
  EXPECT_THROW(ReadMap(dir.path().string()), InputError);
}

TEST(MapIo, UnreadableImageThrows) {
  TempDir dir;
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "images/1.png", "not a png");
  ExpectReadError(dir.path(), "frames.csv", 3, "image");
}

TEST(MapIo, ImageOfWrongSizeThrows) {
  TempDir dir;
  WriteBaseMap(dir.path());
  cv::imwrite(dir / "images/9.png", PatternImage(9, CV_8UC1, 32, 24));
  ExpectReadError(dir.path(), "frames.csv", 4, "image");
}

TEST(MapIo, MapWithoutFramesThrows) {
  TempDir dir;
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "frames.csv",
            "id,timestamp,image,tx,ty,tz,qx,qy,qz,qw,a,b\n");
  ExpectReadError(dir.path(), "frames.csv", 1, "");
}

TEST(MapIo, MapWithoutObservationsThrows) {
  TempDir dir;
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "observations.csv", "point,target\n\n");
  ExpectReadError(dir.path(), "observations.csv", 1, "");
}

TEST(MapIo, EmptyCsvFileThrows) {
  TempDir dir;
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "points.csv", "");
  ExpectReadError(dir.path(), "points.csv", 1, "");
}

struct MalformedCase {
  std::string name;
  std::string file;         // the file to edit
  int line;                 // the line to replace (appended when past the end)
  std::string replacement;  // its new text
  int error_line;           // the line the error must name
  std::string field;        // the field the error must name
};

class MapIoMalformed : public testing::TestWithParam<MalformedCase> {};

TEST_P(MapIoMalformed, ThrowsNamingFileLineAndField) {
  TempDir dir;
  WriteBaseMap(dir.path());
  const MalformedCase& c = GetParam();
  ReplaceLine(dir.path() / c.file, c.line, c.replacement);
  ExpectReadError(dir.path(), c.file, c.error_line, c.field);
}

const std::string kF = "frames.csv";
const std::string kP = "points.csv";
const std::string kO = "observations.csv";
const std::string kL = "loops.csv";
const std::string kY = "map.yaml";

INSTANTIATE_TEST_SUITE_P(
    Cases, MapIoMalformed,
    testing::Values(
        // frames.csv
        MalformedCase{"FramesBadHeader", kF, 1,
                      "id,time,image,tx,ty,tz,qx,qy,qz,qw,a,b", 1, "timestamp"},
        MalformedCase{"FramesHeaderMissingColumn", kF, 1,
                      "id,timestamp,image,tx,ty,tz,qx,qy,qz,qw,a", 1, "b"},
        MalformedCase{"FramesHeaderExtraColumn", kF, 1,
                      "id,timestamp,image,tx,ty,tz,qx,qy,qz,qw,a,b,c", 1, "c"},
        MalformedCase{"FramesMissingColumn", kF, 3,
                      "1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1", 3, "b"},
        MalformedCase{"FramesExtraColumn", kF, 3,
                      "1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,2,7", 3,
                      "column 13"},
        MalformedCase{"FramesNonNumeric", kF, 3,
                      "1,10.5,images/1.png,abc,0,0,0.6,0,0,0.8,0.1,2", 3, "tx"},
        MalformedCase{"FramesEmptyField", kF, 3,
                      "1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,,2", 3, "a"},
        MalformedCase{"FramesNaN", kF, 3,
                      "1,10.5,images/1.png,0.1,nan,0,0.6,0,0,0.8,0.1,2", 3,
                      "ty"},
        MalformedCase{"FramesInf", kF, 3,
                      "1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,-inf", 3,
                      "b"},
        MalformedCase{"FramesTimestampNotFinite", kF, 3,
                      "1,inf,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,2", 3,
                      "timestamp"},
        MalformedCase{"FramesDuplicateId", kF, 4,
                      "4,11.0,images/9.png,0.2,0,0.05,0,0,0,1,0,0", 4, "id"},
        MalformedCase{"FramesNegativeId", kF, 3,
                      "-1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,2", 3,
                      "id"},
        MalformedCase{"FramesNonIntegerId", kF, 3,
                      "1.0,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,2", 3,
                      "id"},
        MalformedCase{"FramesQuaternionFarFromUnit", kF, 3,
                      "1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.81,0.1,2", 3,
                      "qx..qw"},
        MalformedCase{"FramesQuaternionJustOutsideTolerance", kF, 3,
                      "1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.800002,0.1,2", 3,
                      "qx..qw"},
        MalformedCase{"FramesMissingImage", kF, 3,
                      "1,10.5,images/2.png,0.1,0,0,0.6,0,0,0.8,0.1,2", 3,
                      "image"},
        MalformedCase{"FramesAbsoluteImagePath", kF, 3,
                      "1,10.5,/images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,2", 3,
                      "image"},
        MalformedCase{"FramesImageOutsideMap", kF, 3,
                      "1,10.5,../images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,2", 3,
                      "image"},
        // points.csv
        MalformedCase{"PointsBadHeader", kP, 1, "id,host,u,v,depth", 1,
                      "inv_dist"},
        MalformedCase{"PointsMissingColumn", kP, 3, "3,1,40.5,30", 3,
                      "inv_dist"},
        MalformedCase{"PointsExtraColumn", kP, 3, "3,1,40.5,30,0.25,1", 3,
                      "column 6"},
        MalformedCase{"PointsNonNumeric", kP, 3, "3,1,40.5,3O,0.25", 3, "v"},
        MalformedCase{"PointsNaN", kP, 3, "3,1,40.5,30,NaN", 3, "inv_dist"},
        MalformedCase{"PointsDuplicateId", kP, 4, "10,9,0,47,1.0", 4, "id"},
        MalformedCase{"PointsUnknownHost", kP, 3, "3,5,40.5,30,0.25", 3,
                      "host"},
        MalformedCase{"PointsInvDistZero", kP, 3, "3,1,40.5,30,0", 3,
                      "inv_dist"},
        MalformedCase{"PointsInvDistNegative", kP, 3, "3,1,40.5,30,-0.25", 3,
                      "inv_dist"},
        MalformedCase{"PointsUOutsideImage", kP, 3, "3,1,63.5,30,0.25", 3,
                      "u"},
        MalformedCase{"PointsVOutsideImage", kP, 3, "3,1,40.5,-0.5,0.25", 3,
                      "v"},
        // observations.csv
        MalformedCase{"ObservationsBadHeader", kO, 1, "point,frame", 1,
                      "target"},
        MalformedCase{"ObservationsMissingColumn", kO, 3, "10", 3, "target"},
        MalformedCase{"ObservationsExtraColumn", kO, 3, "10,9,1", 3,
                      "column 3"},
        MalformedCase{"ObservationsUnknownPoint", kO, 3, "11,9", 3, "point"},
        MalformedCase{"ObservationsUnknownTarget", kO, 3, "10,2", 3, "target"},
        MalformedCase{"ObservationsTargetIsHost", kO, 3, "10,4", 3, "target"},
        MalformedCase{"ObservationsNegativeTarget", kO, 3, "10,-9", 3,
                      "target"},
        MalformedCase{"ObservationsDuplicate", kO, 6, "10,9", 6, "target"},
        // loops.csv
        MalformedCase{"LoopsBadHeader", kL, 1, "a,b,tx,ty,tz,qx,qy,qz,qw,scale",
                      1, "s"},
        MalformedCase{"LoopsUnknownFrameA", kL, 3, "5,9,,,,,,,,", 3, "a"},
        MalformedCase{"LoopsUnknownFrameB", kL, 3, "1,8,,,,,,,,", 3, "b"},
        MalformedCase{"LoopsSameFrame", kL, 3, "9,9,,,,,,,,", 3, "b"},
        MalformedCase{"LoopsScaleZero", kL, 2, "4,9,0.2,0,0.05,0,0,0,1,0", 2,
                      "s"},
        MalformedCase{"LoopsScaleNegative", kL, 2,
                      "4,9,0.2,0,0.05,0,0,0,1,-1", 2, "s"},
        MalformedCase{"LoopsPartialMeasurement", kL, 3, "1,9,0.1,,,,,,,", 3,
                      "ty"},
        MalformedCase{"LoopsMissingColumn", kL, 2, "4,9,0.2,0,0.05,0,0,0,1", 2,
                      "s"},
        MalformedCase{"LoopsQuaternionFarFromUnit", kL, 2,
                      "4,9,0.2,0,0.05,0,0,0,1.1,1", 2, "qx..qw"},
        // groundtruth.tum
        MalformedCase{"GroundTruthNonNumeric", "groundtruth.tum", 3,
                      "10.5 0.1 0 x 0 0 0 1", 3, "tz"},
        // map.yaml
        MalformedCase{"YamlUnknownKey", kY, 14, "extra: 1", 14, "extra"},
        MalformedCase{"YamlUnknownCameraKey", kY, 5, "  wdth: 64", 5,
                      "camera.wdth"},
        MalformedCase{"YamlWrongFormat", kY, 1, "format: colmap", 1, "format"},
        MalformedCase{"YamlWrongVersion", kY, 2, "version: 2", 2, "version"},
        MalformedCase{"YamlNonIntegerVersion", kY, 2, "version: one", 2,
                      "version"},
        MalformedCase{"YamlMissingKey", kY, 10, "", 1, "points"},
        MalformedCase{"YamlMissingCameraKey", kY, 6, "", 4, "camera.height"},
        MalformedCase{"YamlFileNotFound", kY, 10, "points: nothere.csv", 10,
                      "points"},
        MalformedCase{"YamlUnknownCameraModel", kY, 4, "  model: fisheye", 4,
                      "camera.model"},
        MalformedCase{"YamlWrongDistortionCount", kY, 8, "  distortion: [0.1]",
                      8, "camera.distortion"},
        MalformedCase{"YamlPinholeWithDistortion", kY, 4, "  model: pinhole",
                      8, "camera.distortion"},
        MalformedCase{"YamlWrongIntrinsicsCount", kY, 7,
                      "  intrinsics: [50.0, 51.0, 31.5]", 7,
                      "camera.intrinsics"},
        MalformedCase{"YamlNonPositiveFocalLength", kY, 7,
                      "  intrinsics: [50.0, 0, 31.5, 23.5]", 7,
                      "camera.intrinsics"},
        MalformedCase{"YamlNonNumericIntrinsic", kY, 7,
                      "  intrinsics: [50.0, x, 31.5, 23.5]", 7,
                      "camera.intrinsics[1]"},
        MalformedCase{"YamlZeroWidth", kY, 5, "  width: 0", 5, "camera.width"}),
    [](const testing::TestParamInfo<MalformedCase>& info) {
      return info.param.name;
    });

TEST(WriteMap, ReplacesAnExistingMap) {
  TempDir dir;
  const Map old_map = MakeMap(CameraModel::kRadTan);
  const std::vector<cv::Mat> images = MakeImages(old_map);
  WriteMap(old_map, dir / "map", &images);

  Map new_map = MakeMap(CameraModel::kPinhole);
  new_map.loops.clear();
  new_map.groundtruth.clear();
  new_map.frames[0].image = "other/7.png";
  WriteMap(new_map, dir / "map", &images);

  ExpectSameMap(new_map, ReadMap(dir / "map"));
  EXPECT_FALSE(fs::exists(dir.path() / "map/loops.csv"));
  EXPECT_FALSE(fs::exists(dir.path() / "map/images/7.png"));
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"map"});
}

TEST(WriteMap, FailedWriteKeepsTheOldMap) {
  TempDir dir;
  const Map old_map = MakeMap(CameraModel::kKannalaBrandt);
  const std::vector<cv::Mat> images = MakeImages(old_map);
  WriteMap(old_map, dir / "map", &images);

  Map new_map = old_map;
  new_map.points.pop_back();
  new_map.directory = dir / "nowhere";  // no images to link from
  try {
    WriteMap(new_map, dir / "map");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos)
        << e.what();
  }
  ExpectSameMap(old_map, ReadMap(dir / "map"));
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"map"});
}

TEST(WriteMap, FailedWriteLeavesNothingBehind) {
  TempDir dir;
  Map map = MakeMap(CameraModel::kPinhole);
  map.directory = dir / "nowhere";
  EXPECT_THROW(WriteMap(map, dir / "map"), InputError);
  EXPECT_TRUE(Entries(dir.path()).empty());
}

TEST(WriteMap, RefusesToReplaceADirectoryThatIsNotAMap) {
  TempDir dir;
  WriteText(dir.path() / "data/notes.txt", "keep me");
  const Map map = MakeMap(CameraModel::kPinhole);
  const std::vector<cv::Mat> images = MakeImages(map);
  EXPECT_THROW(WriteMap(map, dir / "data", &images), InputError);
  EXPECT_EQ(ReadText(dir.path() / "data/notes.txt"), "keep me");
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"data"});
}

TEST(WriteMap, RewritesAMapInPlace) {
  TempDir dir;
  const Map map = MakeMap(CameraModel::kRadTan);
  const std::vector<cv::Mat> images = MakeImages(map);
  WriteMap(map, dir / "map", &images);
  Map read = ReadMap(dir / "map");
  read.frames[1].a = 0.5;
  WriteMap(read, dir / "map");  // links the images from the map itself
  const Map reread = ReadMap(dir / "map");
  EXPECT_EQ(reread.frames[1].a, 0.5);
  ExpectSameMap(read, reread);
  EXPECT_EQ(Entries(dir.path()), std::set<std::string>{"map"});
}

TEST(WriteMap, CreatesMissingParentsAndAcceptsATrailingSlash) {
  TempDir dir;
  const Map map = MakeMap(CameraModel::kPinhole);
  const std::vector<cv::Mat> images = MakeImages(map);
  WriteMap(map, dir / "out/run/map/", &images);
  ExpectSameMap(map, ReadMap(dir / "out/run/map"));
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
