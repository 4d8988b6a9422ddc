#include "common/map/trajectory.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/util/error.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

using test_support::ScopedTempDir;

constexpr char kTempPrefix[] = "dpba_trajectory_test";

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::vector<TimedPose> RandomPoses(int count) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<TimedPose> poses;
  double timestamp = 1403715280.562143087;
  for (int i = 0; i < count; ++i) {
    timestamp += 0.05 + 0.01 * normal(rng);
    const Quat q(normal(rng), normal(rng), normal(rng), normal(rng));
    const Vec3 t(10 * normal(rng), 1e-3 * normal(rng), 1e4 * normal(rng));
    poses.push_back({timestamp, SE3(q, t)});
  }
  poses.push_back({0.1, SE3()});
  poses.push_back({1e-7, SE3(Quat(0.5, 0.5, 0.5, 0.5), Vec3(-0.0, 1e-300, 3))});
  return poses;
}

TEST(Tum, RoundTripIsExact) {
  const ScopedTempDir dir(kTempPrefix);
  const std::vector<TimedPose> poses = RandomPoses(50);
  WriteTum(dir.File("a.tum"), poses);
  const std::vector<TimedPose> read = ReadTum(dir.File("a.tum"));
  ASSERT_EQ(read.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(read[i].timestamp, poses[i].timestamp) << i;
    EXPECT_EQ(read[i].world_from_cam.translation,
              poses[i].world_from_cam.translation)
        << i;
    EXPECT_EQ(read[i].world_from_cam.rotation.coeffs(),
              poses[i].world_from_cam.rotation.coeffs())
        << i;
  }
  WriteTum(dir.File("b.tum"), read);
  std::ifstream a(dir.File("a.tum")), b(dir.File("b.tum"));
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}),
            std::string(std::istreambuf_iterator<char>(b), {}));
}

TEST(Tum, SkipsCommentsBlankLinesAndCarriageReturns) {
  const ScopedTempDir dir(kTempPrefix);
  WriteText(dir.File("a.tum"),
            "# timestamp tx ty tz qx qy qz qw\n"
            "\n"
            "1.5 1 2 3 0 0 0 1\r\n"
            "  # indented comment\n"
            "2.5\t4 5 6  0 0 1 0\n");
  const std::vector<TimedPose> poses = ReadTum(dir.File("a.tum"));
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].timestamp, 1.5);
  EXPECT_EQ(poses[0].world_from_cam.translation, Vec3(1, 2, 3));
  EXPECT_EQ(poses[1].timestamp, 2.5);
  EXPECT_EQ(poses[1].world_from_cam.rotation.coeffs(),
            Quat(0, 0, 0, 1).coeffs());
}

TEST(Tum, NormalisesQuaternionWithinTolerance) {
  const ScopedTempDir dir(kTempPrefix);
  WriteText(dir.File("a.tum"), "0 0 0 0 0 0 0 1.0005\n");
  const std::vector<TimedPose> poses = ReadTum(dir.File("a.tum"));
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_DOUBLE_EQ(poses[0].world_from_cam.rotation.norm(), 1.0);
  EXPECT_THROW(ReadTum(dir.File("a.tum"), 1e-6), InputError);
}

TEST(Tum, MissingFileThrows) {
  const ScopedTempDir dir(kTempPrefix);
  try {
    ReadTum(dir.File("missing.tum"));
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.tum"), std::string::npos);
  }
}

struct MalformedTumCase {
  std::string name;
  std::string bad_line;  // becomes line 3
  std::string field;
};

class TumMalformed : public testing::TestWithParam<MalformedTumCase> {};

TEST_P(TumMalformed, ThrowsNamingFileLineAndField) {
  const ScopedTempDir dir(kTempPrefix);
  const std::string path = dir.File("bad.tum");
  WriteText(path, "# comment\n1 0 0 0 0 0 0 1\n" + GetParam().bad_line +
                      "\n3 0 0 0 0 0 0 1\n");
  try {
    ReadTum(path);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path + ":3:"), std::string::npos) << what;
    EXPECT_NE(what.find("'" + GetParam().field + "'"), std::string::npos)
        << what;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, TumMalformed,
    testing::Values(
        MalformedTumCase{"MissingColumn", "2 0 0 0 0 0 1", "qw"},
        MalformedTumCase{"ExtraColumn", "2 0 0 0 0 0 0 1 5", "column 9"},
        MalformedTumCase{"NonNumeric", "2 0 x 0 0 0 0 1", "ty"},
        MalformedTumCase{"TrailingGarbage", "2 0 0 0 0 0 0 1x", "qw"},
        MalformedTumCase{"NaN", "2 0 0 nan 0 0 0 1", "tz"},
        MalformedTumCase{"Inf", "inf 0 0 0 0 0 0 1", "timestamp"},
        MalformedTumCase{"QuaternionNotUnit", "2 0 0 0 0 0 0 2", "qx..qw"},
        MalformedTumCase{"CommaSeparated", "2,0,0,0,0,0,0,1", "tx"}),
    [](const testing::TestParamInfo<MalformedTumCase>& info) {
      return info.param.name;
    });

}  // namespace
}  // namespace dpba
