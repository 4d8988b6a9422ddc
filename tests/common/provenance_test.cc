// provenance.yaml: the stages applied to a map, read and written with it.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "common/map/map_io.h"
#include "common/util/error.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

class Provenance : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("provenance_test_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    // Two frames, one point seen from the other frame.
    map_.camera =
        Camera(CameraModel::kPinhole, 32, 24, {30.0, 30.0, 15.5, 11.5}, {});
    for (int i = 0; i < 2; ++i) {
      Frame frame;
      frame.id = i;
      frame.timestamp = i;
      frame.image = "images/" + std::to_string(i) + ".png";
      map_.frames.push_back(frame);
      images_.push_back(cv::Mat(24, 32, CV_8UC1, cv::Scalar(40 + 50 * i)));
    }
    Point point;
    point.id = 7;
    point.host = 0;
    point.uv_host = Vec2(10.0, 12.0);
    point.inv_dist_host = 0.5;
    map_.points.push_back(point);
    map_.observations.push_back({7, 1});
    map_.RebuildIndex();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write() {
    const std::string path = (dir_ / "map").string();
    WriteMap(map_, path, &images_);
    return path;
  }
  // The message of reading the map with `provenance` as its provenance.yaml.
  std::string ReadError(const std::string& provenance) {
    const std::string path = Write();
    std::ofstream(fs::path(path) / kProvenanceFile) << provenance;
    try {
      ReadMap(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
  Map map_;
  std::vector<cv::Mat> images_;
};

TEST_F(Provenance, AbsentForAMapWithNothingApplied) {
  const std::string path = Write();
  EXPECT_FALSE(fs::exists(fs::path(path) / kProvenanceFile));
  EXPECT_TRUE(ReadMap(path).applied_stages.empty());
}

TEST_F(Provenance, RoundTripsTheStagesInOrder) {
  map_.applied_stages = {"pgo", "augment", "pba", "pba"};
  const Map read = ReadMap(Write());
  EXPECT_EQ(read.applied_stages, map_.applied_stages);
  EXPECT_TRUE(WasApplied(read, "pgo"));
  EXPECT_FALSE(WasApplied(read, "dpba"));
}

TEST_F(Provenance, UnknownStageIsNamedWithFileAndLine) {
  const std::string error = ReadError("applied:\n  - pgo\n  - bundle\n");
  EXPECT_NE(error.find("provenance.yaml:3"), std::string::npos) << error;
  EXPECT_NE(error.find("applied[1]"), std::string::npos) << error;
  EXPECT_NE(error.find("'bundle'"), std::string::npos) << error;
}

TEST_F(Provenance, UnknownKeyAndWrongTypeAreErrors) {
  std::string error = ReadError("applied: [pgo]\nby: me\n");
  EXPECT_NE(error.find("'by'"), std::string::npos) << error;
  error = ReadError("applied: pgo\n");
  EXPECT_NE(error.find("expected a list of stage names"), std::string::npos)
      << error;
}

}  // namespace
}  // namespace dpba
