// dpba_import on sequences in their published layouts: TUM RGB-D fr1_rpy
// (the shared data, when present) from the drifted ground truth with the
// keyframes selected and loops on; a EuRoC MAV mav0/ folder made of the
// shared EuRoC keyframes, against the import of the same images as folders;
// and the bad inputs of --tum and --euroc.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "common/map/map_io.h"
#include "common/map/observation_graph.h"
#include "common/map/trajectory.h"
#include "common/util/timer.h"
#include "import/euroc_calibration.h"
#include "tests/support/euroc_data.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

using test_support::kEurocDir;
using test_support::kTumFr1RpyDir;

const fs::path kTumFr1Camera =
    fs::path(DPBA_SOURCE_DIR) / "deploy" / "cameras" / "tum_fr1.yaml";
// The drift of bench/tum_import.sh (docs/import.md, fr1_rpy): 0.05 deg and
// 10 % of the step per keyframe step, 0.02 deg and 1 mm per frame.
constexpr char kDrift[] =
    " --set drift.rotation_sigma_deg=0.05 --set drift.translation_sigma=0.1"
    " --set drift.frame_rotation_sigma_deg=0.02"
    " --set drift.frame_translation_sigma=0.001";
// fr1_rpy's 180 images turn fast (docs/import.md "Keyframes"): with the
// default rule about a third become keyframes.
constexpr int kMinKeyframes = 30;
constexpr int kMaxKeyframes = 120;
constexpr int kMaxObservationsPerPoint = 8;  // observations.max_per_point
constexpr int kLoopsPerKeyframe = 8;  // loops.candidates.max_per_keyframe
// s; the import takes about 25 s on 2 cores, of which the loops 17.5 s
// (8 per keyframe at most, 361 of 2,424 candidates).
constexpr double kMaxImportSeconds = 240.0;

CommandResult RunImport(const std::string& args) {
  return RunCommand(std::string("'") + DPBA_BINARY_DIR + "/bin/dpba_import' " +
                    args);
}

// The integer after `pattern`'s one group in `output`; -1 when absent.
long long Count(const std::string& output, const std::string& pattern) {
  std::smatch match;
  return std::regex_search(output, match, std::regex(pattern))
             ? std::stoll(match[1])
             : -1;
}

TEST(TumImport, Fr1RpyInItsPublishedLayoutWithKeyframesAndLoops) {
  DPBA_SKIP_WITHOUT_TUM_DATA();
  test_support::ScopedTempDir dir("tum_import_test");
  const fs::path out = dir.File("map");
  const auto start = std::chrono::steady_clock::now();
  const CommandResult run =
      RunImport("--tum " + Quoted(kTumFr1RpyDir) + " --calibration " +
                Quoted(kTumFr1Camera) + " --out " + Quoted(out) + kDrift);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // A guard against work that grows with the square of the keyframes, not
  // a speed figure (bench/tum_import.sh measures it: about 25 s).
  EXPECT_LT(SecondsSince(start), kMaxImportSeconds);
  // Every phase logs its progress to the end.
  for (const char* phase : {"import: images", "import: observations"}) {
    EXPECT_NE(run.output.find(std::string(phase) + " "), std::string::npos)
        << phase << "\n"
        << run.output;
  }
  const Map map = ReadMap(out.string());
  EXPECT_EQ(Count(run.output, "of (\\d+) images are keyframes"), 180);
  EXPECT_GE(static_cast<int>(map.frames.size()), kMinKeyframes);
  EXPECT_LE(static_cast<int>(map.frames.size()), kMaxKeyframes);
  ASSERT_FALSE(map.points.empty());
  std::vector<int> per_point(map.points.size(), 0);
  for (const Observation& observation : map.observations) {
    ++per_point[map.PointIndex(observation.point)];
  }
  EXPECT_LE(*std::max_element(per_point.begin(), per_point.end()),
            kMaxObservationsPerPoint);
  int64_t num_components = 0;
  ObservationGraph(map).ComponentLabels(&num_components);
  EXPECT_EQ(num_components, 1);
  EXPECT_FALSE(map.groundtruth.empty());
  // The loop work is bounded per keyframe: each measured pair uses two
  // keyframes' budgets.
  const long long considered =
      Count(run.output, "loops: (\\d+) candidates considered");
  const long long measured = Count(run.output, "(\\d+) measured");
  ASSERT_GE(considered, 0) << run.output;
  ASSERT_GE(measured, 0) << run.output;
  EXPECT_LE(measured,
            kLoopsPerKeyframe * static_cast<long long>(map.frames.size()) / 2);
}

// A copy of fr1_rpy's lists (the images stay where they are) that a case
// below edits.
class TumBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    DPBA_SKIP_WITHOUT_TUM_DATA();
    for (const char* name : {"rgb", "depth"}) {
      fs::create_directory_symlink(kTumFr1RpyDir / name, dir_.path() / name);
    }
    for (const char* name : {"rgb.txt", "depth.txt", "groundtruth.txt"}) {
      fs::copy_file(kTumFr1RpyDir / name, dir_.path() / name);
    }
  }

  CommandResult Import() {
    return RunImport("--tum " + Quoted(dir_.path()) + " --calibration " +
                     Quoted(kTumFr1Camera) + " --out " + Quoted(out()) +
                     " --set loops.enabled=false");
  }
  fs::path out() const { return dir_.path() / "map"; }

  test_support::ScopedTempDir dir_{"tum_bad_input_test"};
};

// Fails with exit 1 naming `expected` (a file, and its line when given),
// and writes no map.
void ExpectCleanFailure(const CommandResult& run, const fs::path& out,
                        const std::string& expected) {
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find(expected), std::string::npos) << expected << "\n"
                                                          << run.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(TumBadInput, AFolderWithoutRgbTxt) {
  fs::remove(dir_.path() / "rgb.txt");
  ExpectCleanFailure(Import(), out(), (dir_.path() / "rgb.txt").string());
}

TEST_F(TumBadInput, ADepthListThatPairsNoImage) {
  // Depth images that exist, at stamps a minute before every image.
  std::ofstream(dir_.path() / "depth.txt")
      << "# depth maps\n"
         "1305031169.528784 depth/1305031229.528784.png\n"
         "1305031169.596617 depth/1305031229.596617.png\n";
  const CommandResult run = Import();
  ExpectCleanFailure(run, out(), (dir_.path() / "depth.txt").string());
  EXPECT_NE(run.output.find("pairs no image"), std::string::npos) << run.output;
}

TEST_F(TumBadInput, GroundTruthThatMissesTheImages) {
  std::ofstream(dir_.path() / "groundtruth.txt")
      << "# ground truth\n1.0 0 0 0 0 0 0 1\n1.01 0 0 0 0 0 0 1\n";
  ExpectCleanFailure(Import(), out(),
                     (dir_.path() / "groundtruth.txt").string());
}

TEST_F(TumBadInput, AFiveCoefficientCameraWithAWrongCount) {
  const fs::path camera = dir_.path() / "camera.yaml";
  std::ofstream(camera) << "camera:\n"
                           "  model: radtan\n"
                           "  width: 640\n"
                           "  height: 480\n"
                           "  intrinsics: [517.3, 516.5, 318.6, 255.3]\n"
                           "  distortion: [0.2624, -0.9531, -0.0054, 0.0026, "
                           "1.1633, 0.1]\n";
  const CommandResult run =
      RunImport("--tum " + Quoted(dir_.path()) + " --calibration " +
                Quoted(camera) + " --out " + Quoted(out()));
  ExpectCleanFailure(run, out(), camera.string() + ":6");
  EXPECT_NE(run.output.find("distortion"), std::string::npos) << run.output;
}

// Writes a EuRoC MAV mav0/ folder as published from the first
// `num_images` shared keyframes: cam0/ and cam1/ with data.csv (the images
// linked into data/) and sensor.yaml, and the body's ground truth in
// state_groundtruth_estimate0/data.csv, world_from_body = world_from_cam0
// inv(T_BS_cam0), at the cam0 ground truth's stamps.
void WriteEurocMav0(const fs::path& mav0, size_t num_images) {
  for (const char* cam : {"cam0", "cam1"}) {
    fs::create_directories(mav0 / cam / "data");
    fs::copy_file(kEurocDir / cam / "sensor.yaml", mav0 / cam / "sensor.yaml");
    std::vector<fs::path> images;
    for (const fs::directory_entry& entry :
         fs::directory_iterator(kEurocDir / cam)) {
      if (entry.path().extension() == ".jpg") images.push_back(entry.path());
    }
    std::sort(images.begin(), images.end());
    images.resize(std::min(images.size(), num_images));
    std::ofstream list(mav0 / cam / "data.csv");
    list << "#timestamp [ns],filename\n";
    for (const fs::path& image : images) {
      fs::create_symlink(image, mav0 / cam / "data" / image.filename());
      list << image.stem().string() << "," << image.filename().string() << "\n";
    }
  }
  const SE3 body_from_cam0 =
      *importer::ReadEurocCamera((kEurocDir / "cam0" / "sensor.yaml").string())
           .body_from_sensor;
  fs::create_directories(mav0 / "state_groundtruth_estimate0");
  std::ofstream groundtruth(mav0 / "state_groundtruth_estimate0" / "data.csv");
  groundtruth << "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],"
                 "q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],v_RS_R_x,v_RS_R_y,"
                 "v_RS_R_z,b_w_RS_S_x,b_w_RS_S_y,b_w_RS_S_z,b_a_RS_S_x,"
                 "b_a_RS_S_y,b_a_RS_S_z\n";
  groundtruth.precision(17);
  for (const TimedPose& pose :
       ReadTum((kEurocDir / "groundtruth_cam0.tum").string())) {
    const SE3 world_from_body = pose.world_from_cam * body_from_cam0.Inverse();
    const Vec3& p = world_from_body.translation;
    const Quat& q = world_from_body.rotation;
    groundtruth << std::llround(pose.timestamp * 1e9) << "," << p.x() << ","
                << p.y() << "," << p.z() << "," << q.w() << "," << q.x() << ","
                << q.y() << "," << q.z() << ",0,0,0,0,0,0,0,0,0\n";
  }
}

// --euroc reads the published layout: the stereo keyframes start at the
// cam0 ground truth (converted back from the body's by T_BS, interpolated
// over the keyframes' gaps to the image stamps, 0.1 us away), with points
// from the stereo pair.
TEST(EurocImport, Mav0AsPublished) {
  DPBA_SKIP_WITHOUT_EUROC_DATA();
  test_support::ScopedTempDir dir("euroc_layout_test");
  constexpr size_t kImages = 20;  // the first has no ground truth
  WriteEurocMav0(dir.path() / "mav0", kImages);
  const CommandResult run = RunImport(
      "--euroc " + Quoted(dir.path() / "mav0") + " --out " +
      Quoted(dir.File("map")) +
      " --max_points 50 --set keyframes.every=1 --set loops.enabled=false"
      " --set association.skip_images_without_pose=true"
      " --set euroc.max_groundtruth_gap=10");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const Map map = ReadMap(dir.File("map"));
  ASSERT_EQ(map.frames.size(), kImages - 1);
  EXPECT_GT(map.points.size(), 20 * map.frames.size());
  EXPECT_FALSE(map.groundtruth.empty());
  const std::vector<TimedPose> truth =
      ReadTum((kEurocDir / "groundtruth_cam0.tum").string());
  constexpr double kPoseTol = 1e-5;  // m and rad: 0.1 us of motion
  for (const Frame& frame : map.frames) {
    const auto nearest =
        std::min_element(truth.begin(), truth.end(),
                         [&](const TimedPose& x, const TimedPose& y) {
                           return std::abs(x.timestamp - frame.timestamp) <
                                  std::abs(y.timestamp - frame.timestamp);
                         });
    ASSERT_LT(std::abs(nearest->timestamp - frame.timestamp), 1e-6);
    const SE3 difference = frame.cam_from_world * nearest->world_from_cam;
    EXPECT_LT(difference.translation.norm(), kPoseTol) << frame.id;
    EXPECT_LT(difference.rotation.vec().norm(), kPoseTol) << frame.id;
  }
}

// A EuRoC mav0/ folder as published, made of the shared keyframes: cam0's
// data.csv names an image that is not there.
TEST(EurocImport, ADataCsvThatNamesAMissingFile) {
  DPBA_SKIP_WITHOUT_EUROC_DATA();
  test_support::ScopedTempDir dir("euroc_bad_input_test");
  const fs::path mav0 = dir.path() / "mav0";
  for (const char* cam : {"cam0", "cam1"}) {
    fs::create_directories(mav0 / cam / "data");
    fs::copy_file(kEurocDir / cam / "sensor.yaml", mav0 / cam / "sensor.yaml");
    std::ofstream(mav0 / cam / "data.csv")
        << "#timestamp [ns],filename\n"
        << "1403715273262142976,1403715273262142976.png\n";
  }
  fs::create_directories(mav0 / "state_groundtruth_estimate0");
  std::ofstream(mav0 / "state_groundtruth_estimate0" / "data.csv")
      << "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],"
         "q_RS_x [],q_RS_y [],q_RS_z [],v_RS_R_x [m s^-1],v_RS_R_y [m s^-1],"
         "v_RS_R_z [m s^-1],b_w_RS_S_x [rad s^-1],b_w_RS_S_y [rad s^-1],"
         "b_w_RS_S_z [rad s^-1],b_a_RS_S_x [m s^-2],b_a_RS_S_y [m s^-2],"
         "b_a_RS_S_z [m s^-2]\n"
         "1403715273262142976,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n";
  const fs::path out = dir.path() / "map";
  const CommandResult run =
      RunImport("--euroc " + Quoted(mav0) + " --out " + Quoted(out));
  ExpectCleanFailure(run, out, (mav0 / "cam0" / "data.csv").string() + ":2");
}

}  // namespace
}  // namespace dpba
