// ReadMap on a hand-written map and on malformed edits of it: each error
// names the file, the line and the field.
#include "common/map/map_io.h"

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/util/error.h"
#include "tests/common/map_io_test_util.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;
using map_io_test::PatternImage;
using map_io_test::ReadText;
using map_io_test::WriteText;
using test_support::ScopedTempDir;

constexpr char kTempPrefix[] = "dpba_map_read_test";

// A hand-written map (radtan, 64x48) that the malformed cases below edit.
// Line numbers are 1-based, as in the error messages.
void WriteBaseMap(const fs::path& dir) {
  WriteText(dir / "map.yaml",
            "format: dpba-map\n"                           // 1
            "version: 1\n"                                 // 2
            "camera:\n"                                    // 3
            "  model: radtan\n"                            // 4
            "  width: 64\n"                                // 5
            "  height: 48\n"                               // 6
            "  intrinsics: [50.0, 51.0, 31.5, 23.5]\n"     // 7
            "  distortion: [-0.1, 0.01, 0.001, -0.002]\n"  // 8
            "frames: frames.csv\n"                         // 9
            "points: points.csv\n"                         // 10
            "observations: observations.csv\n"             // 11
            "loops: loops.csv\n"                           // 12
            "groundtruth: groundtruth.tum\n");             // 13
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
  const ScopedTempDir dir(kTempPrefix);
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

TEST(MapIo, ReadsRadTanWithK3) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  ReplaceLine(dir.path() / "map.yaml", 8,
              "  distortion: [-0.1, 0.01, 0.001, -0.002, 0.05]");
  const Map map = ReadMap(dir.path().string());
  EXPECT_EQ(map.camera.distortion(),
            (std::vector<double>{-0.1, 0.01, 0.001, -0.002, 0.05}));
}

TEST(MapIo, RejectsSixRadTanCoefficientsNamingTheAcceptedCounts) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  ReplaceLine(dir.path() / "map.yaml", 8,
              "  distortion: [-0.1, 0.01, 0.001, -0.002, 0.05, 0.0]");
  try {
    ReadMap(dir.path().string());
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(e.what(),
              FormatInputError(
                  (dir.path() / "map.yaml").string(), 8, "camera.distortion",
                  "camera model radtan takes 4 or 5 distortion coefficients, "
                  "got 6"));
  }
}

TEST(MapIo, ToleratesCarriageReturnsBlankLinesAndSpaces) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "observations.csv",
            "point,target\r\n10, 1\r\n\r\n10,9\r\n  \n3,4\r\n7,1");
  EXPECT_EQ(ReadMap(dir.path().string()).observations.size(), 4u);
}

TEST(MapIo, ReadsCrlfFilesWithoutAFinalNewline) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  const Map expected = ReadMap(dir.path().string());
  for (const char* name : {"frames.csv", "points.csv", "observations.csv",
                           "loops.csv", "groundtruth.tum"}) {
    const std::string text = ReadText(dir.path() / name);
    std::string crlf;
    for (char c : text.substr(0, text.size() - 1)) {
      if (c == '\n') crlf += '\r';
      crlf += c;
    }
    WriteText(dir.path() / name, crlf);
  }
  const Map map = ReadMap(dir.path().string());
  ASSERT_EQ(map.frames.size(), expected.frames.size());
  for (size_t i = 0; i < map.frames.size(); ++i) {
    EXPECT_EQ(map.frames[i].image, expected.frames[i].image);
    EXPECT_EQ(map.frames[i].b, expected.frames[i].b);
  }
  ASSERT_EQ(map.points.size(), expected.points.size());
  EXPECT_EQ(map.points.back().inv_dist_host,
            expected.points.back().inv_dist_host);
  ASSERT_EQ(map.observations.size(), expected.observations.size());
  EXPECT_EQ(map.observations.back().target,
            expected.observations.back().target);
  ASSERT_EQ(map.loops.size(), 2u);
  EXPECT_EQ(map.loops[0].a_from_b->scale, 1.02);
  EXPECT_FALSE(map.loops[1].a_from_b.has_value());
  ASSERT_EQ(map.groundtruth.size(), expected.groundtruth.size());
  EXPECT_EQ(map.groundtruth.back().world_from_cam.rotation.coeffs(),
            expected.groundtruth.back().world_from_cam.rotation.coeffs());
}

TEST(MapIo, AcceptsLoopsWithOnlyIds) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "loops.csv", "a,b\n4,9\n1,9\n");
  const Map map = ReadMap(dir.path().string());
  ASSERT_EQ(map.loops.size(), 2u);
  EXPECT_FALSE(map.loops[0].a_from_b.has_value());
}

TEST(MapIo, AcceptsColourAnd16BitImages) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  cv::imwrite(dir.File("images/4.png"), PatternImage(4, CV_8UC3));
  cv::imwrite(dir.File("images/1.png"), PatternImage(1, CV_16UC1));
  EXPECT_EQ(ReadMap(dir.path().string()).frames.size(), 3u);
}

TEST(MapIo, SkipsImagesWhenNotChecked) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  fs::remove(dir.path() / "images/9.png");
  MapReadOptions options;
  options.check_images = false;
  EXPECT_EQ(ReadMap(dir.path().string(), options).frames.size(), 3u);
  ExpectReadError(dir.path(), "frames.csv", 4, "image");
}

TEST(MapIo, MissingDirectoryThrows) {
  const ScopedTempDir dir(kTempPrefix);
  try {
    ReadMap(dir.File("nowhere"));
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos);
  }
}

TEST(MapIo, MissingMapYamlThrows) {
  const ScopedTempDir dir(kTempPrefix);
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
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  fs::remove(dir.path() / "observations.csv");
  ExpectReadError(dir.path(), "map.yaml", 11, "observations");
}

TEST(MapIo, YamlSyntaxErrorThrows) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  ReplaceLine(dir.path() / "map.yaml", 7, "  intrinsics: [50.0, 51.0");
  EXPECT_THROW(ReadMap(dir.path().string()), InputError);
}

TEST(MapIo, UnreadableImageThrows) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "images/1.png", "not a png");
  ExpectReadError(dir.path(), "frames.csv", 3, "image");
}

TEST(MapIo, ImageOfWrongSizeThrows) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  cv::imwrite(dir.File("images/9.png"), PatternImage(9, CV_8UC1, 32, 24));
  ExpectReadError(dir.path(), "frames.csv", 4, "image");
}

TEST(MapIo, MapWithoutFramesThrows) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "frames.csv",
            "id,timestamp,image,tx,ty,tz,qx,qy,qz,qw,a,b\n");
  ExpectReadError(dir.path(), "frames.csv", 1, "");
}

TEST(MapIo, MapWithoutObservationsThrows) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  WriteText(dir.path() / "observations.csv", "point,target\n\n");
  ExpectReadError(dir.path(), "observations.csv", 1, "");
}

TEST(MapIo, EmptyCsvFileThrows) {
  const ScopedTempDir dir(kTempPrefix);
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
  const ScopedTempDir dir(kTempPrefix);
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
        MalformedCase{"PointsUOutsideImage", kP, 3, "3,1,63.5,30,0.25", 3, "u"},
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
        MalformedCase{"LoopsScaleNegative", kL, 2, "4,9,0.2,0,0.05,0,0,0,1,-1",
                      2, "s"},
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
        MalformedCase{"YamlPinholeWithDistortion", kY, 4, "  model: pinhole", 8,
                      "camera.distortion"},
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

// Whole files with more than one problem, or with blank lines and CRLF line
// endings: the error is the one on the earliest line, in full.
struct RewrittenFileCase {
  std::string name;
  std::string file;     // the file to rewrite
  std::string text;     // its new content
  int error_line;       // the line the error must name
  std::string field;    // the field the error must name
  std::string message;  // the rest of the error text
};

class MapIoFirstError : public testing::TestWithParam<RewrittenFileCase> {};

TEST_P(MapIoFirstError, ReportsTheEarliestLineInFull) {
  const ScopedTempDir dir(kTempPrefix);
  WriteBaseMap(dir.path());
  const RewrittenFileCase& c = GetParam();
  WriteText(dir.path() / c.file, c.text);
  try {
    ReadMap(dir.path().string());
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(e.what(), FormatInputError((dir.path() / c.file).string(),
                                         c.error_line, c.field, c.message));
  }
}

const std::string kFramesHeader = "id,timestamp,image,tx,ty,tz,qx,qy,qz,qw,a,b";
const std::string kPointsHeader = "id,host,u,v,inv_dist";

INSTANTIATE_TEST_SUITE_P(
    Cases, MapIoFirstError,
    testing::Values(
        RewrittenFileCase{"FramesRepeatedIdAfterBlankLines", kF,
                          kFramesHeader +
                              "\n4,10.0,images/4.png,0,0,0,0,0,0,1,0,0\n\n"
                              "1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,2\n"
                              " \t\n4,11.0,images/9.png,0.2,0,0.05,0,0,0,1,0,0",
                          6, "id", "duplicate id 4 (first on line 2)"},
        RewrittenFileCase{"FramesRepeatedIdBeforeMissingImage", kF,
                          kFramesHeader +
                              "\n4,10.0,images/4.png,0,0,0,0,0,0,1,0,0\n"
                              "4,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,2\n"
                              "9,11.0,images/2.png,0.2,0,0.05,0,0,0,1,0,0\n",
                          3, "id", "duplicate id 4 (first on line 2)"},
        RewrittenFileCase{
            "FramesCrlfBadLastField", kF,
            kFramesHeader +
                "\r\n4,10.0,images/4.png,0,0,0,0,0,0,1,0,0\r\n"
                "1,10.5,images/1.png,0.1,0,0,0.6,0,0,0.8,0.1,abc\r\n",
            3, "b", "expected a number, got 'abc'"},
        RewrittenFileCase{"PointsRepeatedIdBeforeABadRow", kP,
                          kPointsHeader +
                              "\n10,4,20,15,0.5\n10,1,40.5,30,0.25\n"
                              "7,9,0,47,x\n",
                          3, "id", "duplicate id 10 (first on line 2)"},
        RewrittenFileCase{"PointsBadRowBeforeARepeatedId", kP,
                          kPointsHeader + "\n10,4,20,15,0.5\n3,1,40.5,30,x\n"
                                          "10,9,0,47,1.0\n",
                          3, "inv_dist", "expected a number, got 'x'"},
        RewrittenFileCase{
            "PointsRepeatedIdWithUnknownHost", kP,
            kPointsHeader + "\n10,4,20,15,0.5\n10,5,40.5,30,0.25\n", 3, "id",
            "duplicate id 10 (first on line 2)"},
        RewrittenFileCase{
            "PointsRepeatedIdWithExtraField", kP,
            kPointsHeader + "\n10,4,20,15,0.5\n10,1,40.5,30,0.25,1\n", 3,
            "column 6", "extra field; expected 5 fields, got 6"},
        RewrittenFileCase{"ObservationsRepeatAfterBlankLines", kO,
                          "\npoint,target\n10,1\n\n10,9\n3,4\r\n\r\n10,9\r\n"
                          "7,1",
                          8, "target",
                          "duplicate observation (first on line 5)"},
        RewrittenFileCase{"ObservationsRepeatOnALastLineWithoutNewline", kO,
                          "point,target\n10,1\n10,9\n3,4\n7,1\n10,9", 6,
                          "target", "duplicate observation (first on line 3)"},
        RewrittenFileCase{"ObservationsRepeatBeforeUnknownPoint", kO,
                          "point,target\n10,1\n10,9\n10,1\n11,9\n", 4, "target",
                          "duplicate observation (first on line 2)"},
        RewrittenFileCase{"ObservationsUnknownPointBeforeRepeat", kO,
                          "point,target\n10,1\n11,9\n10,1\n", 3, "point",
                          "unknown point id 11"}),
    [](const testing::TestParamInfo<RewrittenFileCase>& info) {
      return info.param.name;
    });
}  // namespace
}  // namespace dpba
