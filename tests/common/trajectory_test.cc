#include "common/map/trajectory.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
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

// Interpolation is exact to rounding.
constexpr double kInterpolationTol = 1e-12;

// A rotation of `angle` rad about z with the translation (x, 0, 0).
SE3 TurnedAboutZ(double angle, double x) {
  return SE3(Quat(Eigen::AngleAxisd(angle, Vec3::UnitZ())), Vec3(x, 0, 0));
}

TEST(InterpolatePose, LinearTranslationAndSlerpBetweenSamples) {
  const std::vector<TimedPose> sorted = {{1.0, TurnedAboutZ(0.0, 0.0)},
                                         {2.0, TurnedAboutZ(M_PI / 2, 2.0)},
                                         {3.0, TurnedAboutZ(M_PI / 2, 4.0)}};
  const std::optional<SE3> midpoint = InterpolatePose(sorted, 1.5, 1.0);
  ASSERT_TRUE(midpoint);
  EXPECT_NEAR((midpoint->translation - Vec3(1, 0, 0)).norm(), 0.0,
              kInterpolationTol);
  EXPECT_NEAR(midpoint->rotation.angularDistance(
                  Quat(Eigen::AngleAxisd(M_PI / 4, Vec3::UnitZ()))),
              0.0, kInterpolationTol);
  // A quarter of the way the angle is a quarter too (slerp, not nlerp).
  const std::optional<SE3> quarter = InterpolatePose(sorted, 1.25, 1.0);
  ASSERT_TRUE(quarter);
  EXPECT_NEAR((quarter->translation - Vec3(0.5, 0, 0)).norm(), 0.0,
              kInterpolationTol);
  EXPECT_NEAR(quarter->rotation.angularDistance(
                  Quat(Eigen::AngleAxisd(M_PI / 8, Vec3::UnitZ()))),
              0.0, kInterpolationTol);
}

TEST(InterpolatePose, ReturnsTheSampleAtItsStamp) {
  const std::vector<TimedPose> sorted = {{1.0, TurnedAboutZ(0.1, 1.0)},
                                         {5.0, TurnedAboutZ(0.2, 3.0)}};
  // Also with neighbours further apart than max_gap.
  for (const TimedPose& sample : sorted) {
    const std::optional<SE3> pose =
        InterpolatePose(sorted, sample.timestamp, 0.1);
    ASSERT_TRUE(pose);
    EXPECT_EQ(pose->translation, sample.world_from_cam.translation);
    EXPECT_EQ(pose->rotation.coeffs(), sample.world_from_cam.rotation.coeffs());
  }
}

TEST(InterpolatePose, TakesTheShorterArcForOppositeQuaternionSigns) {
  const Quat q(Eigen::AngleAxisd(0.2, Vec3::UnitX()));
  const Quat q_negated(-q.w(), -q.x(), -q.y(), -q.z());
  const std::vector<TimedPose> sorted = {{0.0, SE3(q, Vec3::Zero())},
                                         {1.0, SE3(q_negated, Vec3::Zero())}};
  const std::optional<SE3> pose = InterpolatePose(sorted, 0.5, 1.0);
  ASSERT_TRUE(pose);
  EXPECT_NEAR(pose->rotation.angularDistance(q), 0.0, kInterpolationTol);
}

TEST(InterpolatePose, NoneOutsideTheSpanOrInAGap) {
  const std::vector<TimedPose> sorted = {
      {1.0, SE3()}, {1.01, SE3()}, {1.5, SE3()}, {1.51, SE3()}};
  EXPECT_FALSE(InterpolatePose(sorted, 0.999, 0.1));
  EXPECT_FALSE(InterpolatePose(sorted, 1.511, 0.1));
  EXPECT_TRUE(InterpolatePose(sorted, 1.005, 0.1));
  EXPECT_FALSE(InterpolatePose(sorted, 1.2, 0.1));  // 0.49 s between samples
  EXPECT_TRUE(InterpolatePose(sorted, 1.2, 0.5));
  EXPECT_FALSE(InterpolatePose({}, 1.0, 0.1));
}

}  // namespace
}  // namespace dpba
