#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/map/trajectory.h"
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "import/euroc_sequence.h"
#include "import/tum_sequence.h"
#include "tests/support/cameras.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace importer {
namespace {

namespace fs = std::filesystem;

using test_support::ScopedTempDir;

constexpr char kTempPrefix[] = "sequence_readers_test";
// Interpolation and composition are exact to rounding.
constexpr double kPoseTol = 1e-9;
// Poses interpolated at EuRoC's nanosecond stamps, which seconds as doubles
// near 1.4e9 s resolve to 2.4e-7 s, 10 ms between samples.
constexpr double kEpochStampTol = 1e-4;

void WriteText(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

void WriteGreyImage(const std::string& path) {
  fs::create_directories(fs::path(path).parent_path());
  ASSERT_TRUE(cv::imwrite(path, cv::Mat(24, 32, CV_8UC1, cv::Scalar(100))));
}

void WriteDepthImage(const std::string& path) {
  fs::create_directories(fs::path(path).parent_path());
  ASSERT_TRUE(cv::imwrite(path, cv::Mat(24, 32, CV_16UC1, cv::Scalar(5000))));
}

// The InputError message of `f`, "" when it does not throw one.
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Whether `message` contains `part`.
::testing::AssertionResult Mentions(const std::string& message,
                                    const std::string& part) {
  if (message.find(part) != std::string::npos) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "'" << message << "' does not contain '" << part << "'";
}

// A rotation of `angle` rad about z, then `translation`.
SE3 TurnedAboutZ(double angle, const Vec3& translation) {
  return SE3(Quat(Eigen::AngleAxisd(angle, Vec3::UnitZ())), translation);
}

double AngleBetween(const SE3& a, const SE3& b) {
  return a.rotation.angularDistance(b.rotation);
}

// A TUM line "t tx ty tz qx qy qz qw".
std::string TumLine(const std::string& stamp, const SE3& pose) {
  return stamp + " " + FormatPose(pose, ' ') + "\n";
}

// ---------------------------------------------------------------- TUM RGB-D

// A sequence folder in the published layout: rgb/<stamp>.png and
// depth/<stamp>.png with their lists, and groundtruth.txt when
// `groundtruth` is not empty.
class TumFolder {
 public:
  TumFolder() : dir_(kTempPrefix) {}

  void Write(const std::vector<std::string>& rgb_stamps,
             const std::vector<std::string>& depth_stamps,
             const std::string& groundtruth) {
    std::string rgb = "# color images\n# timestamp filename\n";
    for (const std::string& stamp : rgb_stamps) {
      WriteGreyImage(dir_.File("rgb/" + stamp + ".png"));
      rgb += stamp + " rgb/" + stamp + ".png\n";
    }
    WriteText(rgb_list(), rgb);
    std::string depth = "# depth maps\n# timestamp filename\n";
    for (const std::string& stamp : depth_stamps) {
      WriteDepthImage(dir_.File("depth/" + stamp + ".png"));
      depth += stamp + " depth/" + stamp + ".png\n";
    }
    WriteText(depth_list(), depth);
    if (!groundtruth.empty()) {
      WriteText(groundtruth_file(),
                "# ground truth trajectory\n# timestamp tx ty tz qx qy qz "
                "qw\n" +
                    groundtruth);
    }
  }

  std::string folder() const { return dir_.path().string(); }
  std::string File(const std::string& name) const { return dir_.File(name); }
  std::string rgb_list() const { return dir_.File("rgb.txt"); }
  std::string depth_list() const { return dir_.File("depth.txt"); }
  std::string groundtruth_file() const { return dir_.File("groundtruth.txt"); }

  Sequence Read(
      const std::string& poses = "",
      const TumSequenceOptions& options = TumSequenceOptions(),
      const AssociationOptions& association = AssociationOptions()) const {
    return ReadTumSequence(folder(), camera_, poses, options, association);
  }

 private:
  ScopedTempDir dir_;
  Camera camera_ = test_support::MakeCamera(CameraModel::kPinhole);
};

// Ground truth from 0.9 to 3.1 s at 100 Hz: x = t, a turn about z of t rad.
std::string DenseGroundtruth() {
  std::string text;
  for (int i = 90; i <= 310; ++i) {
    const double t = 0.01 * i;
    text += TumLine(FormatFixed(t), TurnedAboutZ(t, Vec3(t, 0, 0)));
  }
  return text;
}

TEST(TumSequence, ReadsThePublishedLayout) {
  TumFolder tum;
  tum.Write({"1.000000", "2.000000"}, {"1.001000", "2.004000"},
            DenseGroundtruth());
  const Sequence sequence = tum.Read();
  EXPECT_EQ(sequence.depth_source, DepthSource::kDepthImages);
  EXPECT_EQ(sequence.depth_scale, 5000.0);
  EXPECT_FALSE(sequence.stereo);
  EXPECT_EQ(sequence.camera.width(), 752);
  ASSERT_EQ(sequence.frames.size(), 2u);
  EXPECT_EQ(sequence.frames[0].timestamp_ns, 1000000000);
  EXPECT_EQ(sequence.frames[1].timestamp_ns, 2000000000);
  EXPECT_EQ(sequence.frames[0].image, tum.File("rgb/1.000000.png"));
  EXPECT_EQ(sequence.frames[0].depth, tum.File("depth/1.001000.png"));
  EXPECT_EQ(sequence.frames[1].depth, tum.File("depth/2.004000.png"));
  EXPECT_EQ(sequence.num_images_without_depth, 0);
  EXPECT_EQ(sequence.num_images_without_pose, 0);
  // The ground truth is the start, at the images' stamps.
  ASSERT_EQ(sequence.groundtruth.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const double t = 1.0 + i;
    EXPECT_DOUBLE_EQ(sequence.groundtruth[i].timestamp, t);
    const SE3 expected = TurnedAboutZ(t, Vec3(t, 0, 0));
    const SE3& start = sequence.frames[i].world_from_cam;
    EXPECT_NEAR((start.translation - expected.translation).norm(), 0.0,
                kPoseTol);
    EXPECT_NEAR(AngleBetween(start, expected), 0.0, kPoseTol);
    EXPECT_EQ(sequence.groundtruth[i].world_from_cam.translation,
              start.translation);
  }
}

TEST(TumSequence, AssociatesDepthNearestPairFirstAsAssociatePy) {
  TumFolder tum;
  // Pairs within 0.02 s: (1.020, 1.012) 0.008, (1.000, 1.012) 0.012,
  // (1.020, 1.035) 0.015. The nearest is taken first and uses both stamps,
  // so 1.000 has no depth left; pairing image by image in time order would
  // give 1.000 -> 1.012 and 1.020 -> 1.035. 2.000 has no depth near it.
  tum.Write({"1.000", "1.020", "2.000"}, {"1.012", "1.035"},
            DenseGroundtruth());
  const Sequence sequence = tum.Read();
  ASSERT_EQ(sequence.frames.size(), 1u);
  EXPECT_EQ(sequence.frames[0].image, tum.File("rgb/1.020.png"));
  EXPECT_EQ(sequence.frames[0].depth, tum.File("depth/1.012.png"));
  EXPECT_EQ(sequence.num_images_without_depth, 2);

  // An offset moves the depth stamps: 1.012 to 2.000.
  TumSequenceOptions options;
  options.max_depth_time_difference = 0.01;
  options.depth_time_offset = 0.988;
  const Sequence shifted = tum.Read("", options);
  ASSERT_EQ(shifted.frames.size(), 1u);
  EXPECT_EQ(shifted.frames[0].image, tum.File("rgb/2.000.png"));
  EXPECT_EQ(shifted.frames[0].depth, tum.File("depth/1.012.png"));
}

TEST(TumSequence, InterpolatesTheGroundTruthBetweenMocapSamples) {
  TumFolder tum;
  tum.Write({"1.000", "1.003"}, {"1.000", "1.003"},
            TumLine("0.99", TurnedAboutZ(0.0, Vec3(0, 0, 0))) +
                TumLine("1.01", TurnedAboutZ(M_PI / 2, Vec3(2, 0, 4))));
  const Sequence sequence = tum.Read();
  ASSERT_EQ(sequence.groundtruth.size(), 2u);
  // Midway: half the translation and, by slerp, half the angle.
  const SE3& midpoint = sequence.groundtruth[0].world_from_cam;
  EXPECT_NEAR((midpoint.translation - Vec3(1, 0, 2)).norm(), 0.0, kPoseTol);
  EXPECT_NEAR(AngleBetween(midpoint, TurnedAboutZ(M_PI / 4, Vec3::Zero())), 0.0,
              kPoseTol);
  // 0.65 of the way: 0.65 of the angle.
  EXPECT_NEAR(AngleBetween(sequence.groundtruth[1].world_from_cam,
                           TurnedAboutZ(0.65 * M_PI / 2, Vec3::Zero())),
              0.0, kPoseTol);
}

TEST(TumSequence, ImagesOutsideTheGroundTruthOrInAGapHaveNoPose) {
  TumFolder tum;
  // Ground truth from 1.0 to 1.1 and from 1.5 to 1.6 every 0.05 s; images
  // before, in, between (a gap of 0.4 s) and after.
  std::string groundtruth;
  for (const char* stamp : {"1.0", "1.05", "1.1", "1.5", "1.55", "1.6"}) {
    groundtruth += TumLine(stamp, SE3());
  }
  tum.Write({"0.9", "1.02", "1.3", "1.52", "1.7"},
            {"0.9", "1.02", "1.3", "1.52", "1.7"}, groundtruth);
  AssociationOptions skip;
  skip.skip_images_without_pose = true;
  const Sequence sequence = tum.Read("", TumSequenceOptions(), skip);
  ASSERT_EQ(sequence.frames.size(), 2u);
  EXPECT_EQ(sequence.frames[0].image, tum.File("rgb/1.02.png"));
  EXPECT_EQ(sequence.frames[1].image, tum.File("rgb/1.52.png"));
  EXPECT_EQ(sequence.num_images_without_pose, 3);
  EXPECT_EQ(sequence.groundtruth.size(), 2u);

  // A longer tolerance bridges the gap.
  TumSequenceOptions bridging;
  bridging.max_groundtruth_gap = 0.5;
  EXPECT_EQ(tum.Read("", bridging, skip).frames.size(), 3u);

  // Without skipping, the first image without a pose is an error naming it
  // and the ground truth.
  const std::string message = ErrorOf([&] { tum.Read(); });
  EXPECT_TRUE(Mentions(message, tum.File("rgb/0.9.png")));
  EXPECT_TRUE(Mentions(message, tum.groundtruth_file()));
}

TEST(TumSequence, StartsFromTheUsersPosesWhenGiven) {
  TumFolder tum;
  tum.Write({"1.000", "2.000", "3.000"}, {"1.000", "2.000", "3.000"},
            DenseGroundtruth());
  // Poses within the default 1 ms of the first two images only.
  const std::string poses = tum.File("estimate.tum");
  WriteText(poses, TumLine("0.9995", TurnedAboutZ(0.3, Vec3(7, 0, 0))) +
                       TumLine("2.0004", TurnedAboutZ(0.4, Vec3(8, 0, 0))) +
                       TumLine("2.9", TurnedAboutZ(0.5, Vec3(9, 0, 0))));
  const std::string message = ErrorOf([&] { tum.Read(poses); });
  EXPECT_TRUE(Mentions(message, tum.File("rgb/3.000.png")));
  EXPECT_TRUE(Mentions(message, poses));

  AssociationOptions skip;
  skip.skip_images_without_pose = true;
  const Sequence sequence = tum.Read(poses, TumSequenceOptions(), skip);
  ASSERT_EQ(sequence.frames.size(), 2u);
  EXPECT_EQ(sequence.num_images_without_pose, 1);
  EXPECT_EQ(sequence.frames[0].world_from_cam.translation, Vec3(7, 0, 0));
  EXPECT_EQ(sequence.frames[1].world_from_cam.translation, Vec3(8, 0, 0));
  EXPECT_EQ(sequence.frames[1].depth, tum.File("depth/2.000.png"));
  // The ground truth is still read, at the frames' stamps.
  ASSERT_EQ(sequence.groundtruth.size(), 2u);
  EXPECT_NEAR(sequence.groundtruth[1].world_from_cam.translation.x(), 2.0,
              kPoseTol);

  // With the user's poses the ground truth may be missing.
  fs::remove(tum.groundtruth_file());
  const Sequence without = tum.Read(poses, TumSequenceOptions(), skip);
  EXPECT_EQ(without.frames.size(), 2u);
  EXPECT_TRUE(without.groundtruth.empty());
  // Without them it is required.
  EXPECT_TRUE(Mentions(ErrorOf([&] { tum.Read(); }), tum.groundtruth_file()));
}

TEST(TumSequence, RejectsAFolderWithoutRgbTxt) {
  const ScopedTempDir dir(kTempPrefix);
  const Camera camera = test_support::MakeCamera(CameraModel::kPinhole);
  EXPECT_TRUE(Mentions(ErrorOf([&] {
                         ReadTumSequence(dir.path().string(), camera, "",
                                         TumSequenceOptions(),
                                         AssociationOptions());
                       }),
                       dir.File("rgb.txt")));
}

struct BadTumRow {
  std::string name;
  std::string row;  // replaces line 4 of rgb.txt
  std::string field;
};

class TumSequenceBadRow : public ::testing::TestWithParam<BadTumRow> {};

TEST_P(TumSequenceBadRow, NamesTheFileTheLineAndTheField) {
  TumFolder tum;
  tum.Write({"1.000", "2.000"}, {"1.000", "2.000"}, DenseGroundtruth());
  WriteText(tum.rgb_list(), "# color images\n# timestamp filename\n" +
                                std::string("1.000 rgb/1.000.png\n") +
                                GetParam().row + "\n");
  const std::string message = ErrorOf([&] { tum.Read(); });
  EXPECT_TRUE(Mentions(message, tum.rgb_list() + ":4:"));
  EXPECT_TRUE(Mentions(message, "'" + GetParam().field + "'"));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, TumSequenceBadRow,
    ::testing::Values(
        BadTumRow{"ExtraColumn", "2.000 rgb/2.000.png 3", "column 3"},
        BadTumRow{"MissingColumn", "2.000", "filename"},
        BadTumRow{"NonNumericStamp", "2.0x rgb/2.000.png", "timestamp"},
        BadTumRow{"NaNStamp", "nan rgb/2.000.png", "timestamp"},
        BadTumRow{"NegativeStamp", "-2 rgb/2.000.png", "timestamp"},
        BadTumRow{"MissingImage", "2.000 rgb/missing.png", "filename"},
        // A name the file system refuses to look up (ENAMETOOLONG).
        BadTumRow{"FileNameTooLong",
                  "2.000 rgb/" + std::string(300, 'x') + ".png", "filename"},
        BadTumRow{"RepeatedStamp", "1.0 rgb/2.000.png", "timestamp"}),
    [](const ::testing::TestParamInfo<BadTumRow>& info) {
      return info.param.name;
    });

TEST(TumSequence, RejectsAMissingDepthImageNamingTheLine) {
  TumFolder tum;
  tum.Write({"1.000"}, {"1.000"}, DenseGroundtruth());
  WriteText(tum.depth_list(), "1.000 depth/1.000.png\n2.000 depth/2.png\n");
  const std::string message = ErrorOf([&] { tum.Read(); });
  EXPECT_TRUE(Mentions(message, tum.depth_list() + ":2:"));
  EXPECT_TRUE(Mentions(message, "'filename'"));
}

TEST(TumSequence, RejectsDepthThatPairsNoImage) {
  TumFolder tum;
  tum.Write({"1.000", "2.000"}, {"1.500"}, DenseGroundtruth());
  EXPECT_TRUE(Mentions(ErrorOf([&] { tum.Read(); }), tum.depth_list()));
}

TEST(TumSequence, RejectsGroundTruthThatCoversNoImage) {
  TumFolder tum;
  tum.Write({"5.000", "6.000"}, {"5.000", "6.000"}, DenseGroundtruth());
  AssociationOptions skip;
  skip.skip_images_without_pose = true;
  const std::string message =
      ErrorOf([&] { tum.Read("", TumSequenceOptions(), skip); });
  EXPECT_TRUE(Mentions(message, tum.groundtruth_file()));
  EXPECT_TRUE(Mentions(message, "covers none"));
}

TEST(TumSequence, RejectsInvalidOptionsNamingTheField) {
  TumFolder tum;
  tum.Write({"1.000"}, {"1.000"}, DenseGroundtruth());
  TumSequenceOptions options;
  options.depth_scale = 0.0;
  std::string why;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_TRUE(Mentions(why, "depth_scale"));
  EXPECT_THROW(tum.Read("", options), std::invalid_argument);
  options = TumSequenceOptions();
  options.max_groundtruth_gap = -1.0;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_TRUE(Mentions(why, "max_groundtruth_gap"));
}

// The TUM RGB-D benchmark's fr1_rpy (180 images of it) in the published
// layout, from the shared test data.
const fs::path kTumRpyDir = fs::path(DPBA_SHARED_DATA_DIR) / "tum_fr1_rpy";

TEST(TumSequence, ReadsTheBenchmarksFr1Rpy) {
  if (!fs::is_directory(kTumRpyDir)) {
    GTEST_SKIP() << "shared test data not found at " << kTumRpyDir
                 << " (a fresh clone has no ../shared/data)";
  }
  // TUM's published fr1 calibration (plumb-bob, k3 last).
  const Camera camera(CameraModel::kRadTan, 640, 480,
                      {517.3, 516.5, 318.6, 255.3},
                      {0.2624, -0.9531, -0.0054, 0.0026, 1.1633});
  const Sequence sequence =
      ReadTumSequence(kTumRpyDir.string(), camera, "", TumSequenceOptions(),
                      AssociationOptions());
  EXPECT_EQ(sequence.frames.size(), 180u);
  EXPECT_EQ(sequence.num_images_without_depth, 0);
  EXPECT_EQ(sequence.num_images_without_pose, 0);
  ASSERT_EQ(sequence.groundtruth.size(), sequence.frames.size());
  for (const SequenceFrame& frame : sequence.frames) {
    EXPECT_TRUE(fs::is_regular_file(frame.image)) << frame.image;
    EXPECT_TRUE(fs::is_regular_file(frame.depth)) << frame.depth;
  }
  // The mocap runs at 100 Hz and the camera at 0.25 m/s at most: the pose
  // interpolated at an image lies within 1 mm of the nearest sample's
  // (0.74 mm at most on this data).
  const std::vector<TimedPose> mocap =
      ReadTum((kTumRpyDir / "groundtruth.txt").string());
  for (const TimedPose& pose : sequence.groundtruth) {
    const TimedPose* nearest = &mocap.front();
    for (const TimedPose& sample : mocap) {
      if (std::abs(sample.timestamp - pose.timestamp) <
          std::abs(nearest->timestamp - pose.timestamp)) {
        nearest = &sample;
      }
    }
    EXPECT_LT(
        (pose.world_from_cam.translation - nearest->world_from_cam.translation)
            .norm(),
        1e-3)
        << pose.timestamp;
  }
}

// ------------------------------------------------------------- EuRoC MAV

// 4x4 row-major T_BS of `body_from_sensor` in a sensor.yaml.
std::string SensorYaml(const SE3& body_from_sensor) {
  const Mat3 r = body_from_sensor.RotationMatrix();
  const Vec3& t = body_from_sensor.translation;
  std::string data;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) data += FormatDouble(r(row, col)) + ", ";
    data += FormatDouble(t(row)) + ", ";
  }
  return "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
         "  data: [" +
         data +
         "0.0, 0.0, 0.0, 1.0]\nrate_hz: 20\nresolution: [752, 480]\n"
         "camera_model: pinhole\nintrinsics: [458.654, 457.296, 367.215, "
         "248.375]\ndistortion_model: radial-tangential\n"
         "distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, "
         "1.76187114e-05]\n";
}

// A ground-truth row: the body's pose, then velocity and biases.
std::string GroundtruthRow(int64_t timestamp_ns, const SE3& world_from_body) {
  const Vec3& p = world_from_body.translation;
  const Quat& q = world_from_body.rotation;
  std::string row = std::to_string(timestamp_ns);
  for (double value : {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()}) {
    row += "," + FormatDouble(value);
  }
  return row + ",0.1,0.2,0.3,0,0,0,0,0,0\n";
}

const SE3 kBodyFromCam0 =
    SE3(Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX())), Vec3(0.1, 0, 0));
const SE3 kBodyFromCam1 =
    SE3(Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX())), Vec3(0.1, 0.11, 0));

// A mav0/ folder in the published layout. Images at `stamps_ns` in both
// cameras; the body's ground truth given as rows.
class EurocFolder {
 public:
  EurocFolder() : dir_(kTempPrefix) {}

  void Write(const std::vector<int64_t>& stamps_ns,
             const std::string& groundtruth_rows) {
    WriteText(File("cam0/sensor.yaml"), SensorYaml(kBodyFromCam0));
    WriteText(File("cam1/sensor.yaml"), SensorYaml(kBodyFromCam1));
    for (const char* cam : {"cam0", "cam1"}) {
      std::string list = "#timestamp [ns],filename\n";
      for (int64_t stamp : stamps_ns) {
        const std::string name = std::to_string(stamp) + ".png";
        WriteGreyImage(File(std::string(cam) + "/data/" + name));
        list += std::to_string(stamp) + "," + name + "\r\n";
      }
      WriteText(File(std::string(cam) + "/data.csv"), list);
    }
    WriteText(groundtruth_file(),
              "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w "
              "[], q_RS_x [], q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], "
              "v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
              "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m "
              "s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n" +
                  groundtruth_rows);
  }

  std::string folder() const { return (dir_.path() / "mav0").string(); }
  std::string File(const std::string& name) const {
    return dir_.File("mav0/" + name);
  }
  std::string groundtruth_file() const {
    return File("state_groundtruth_estimate0/data.csv");
  }

  Sequence Read(
      const std::string& poses = "",
      const AssociationOptions& association = AssociationOptions()) const {
    return ReadEurocSequence(folder(), poses, EurocSequenceOptions(),
                             association);
  }

 private:
  ScopedTempDir dir_;
};

constexpr int64_t kT0 = 1403715273262142976;
// The body at kT0 and kT0 + 10 ms.
const SE3 kWorldFromBody0 = TurnedAboutZ(M_PI / 2, Vec3(1, 2, 3));
const SE3 kWorldFromBody1 = TurnedAboutZ(M_PI, Vec3(1.02, 2, 3));

std::string TwoSampleGroundtruth() {
  return GroundtruthRow(kT0, kWorldFromBody0) +
         GroundtruthRow(kT0 + 10000000, kWorldFromBody1);
}

TEST(EurocSequence, ReadsTheStereoPairAndTheCam0GroundTruth) {
  EurocFolder euroc;
  euroc.Write({kT0, kT0 + 5000000}, TwoSampleGroundtruth());
  const Sequence sequence = euroc.Read();
  EXPECT_EQ(sequence.depth_source, DepthSource::kStereo);
  EXPECT_EQ(sequence.camera.model(), CameraModel::kRadTan);
  ASSERT_TRUE(sequence.stereo);
  // right_from_left = inv(T_BS_cam1) * T_BS_cam0: cam1 is 0.11 m further
  // along the body's y, which is the cameras' -z, so cam0 sits at z = 0.11
  // in cam1.
  EXPECT_NEAR(
      (sequence.stereo->right_from_left.translation - Vec3(0, 0, 0.11)).norm(),
      0.0, kPoseTol);
  ASSERT_EQ(sequence.frames.size(), 2u);
  EXPECT_EQ(sequence.frames[0].timestamp_ns, kT0);
  EXPECT_EQ(sequence.frames[0].image,
            euroc.File("cam0/data/" + std::to_string(kT0) + ".png"));
  EXPECT_EQ(sequence.frames[0].depth,
            euroc.File("cam1/data/" + std::to_string(kT0) + ".png"));

  // At a sample: world_from_cam0 = world_from_body * T_BS. The camera
  // centre is the body's plus T_BS's translation turned by the body's
  // rotation, 90 deg about z: (1, 2, 3) + (0, 0.1, 0).
  ASSERT_EQ(sequence.groundtruth.size(), 2u);
  const SE3& at_sample = sequence.groundtruth[0].world_from_cam;
  EXPECT_NEAR((at_sample.translation - Vec3(1, 2.1, 3)).norm(), 0.0, kPoseTol);
  const Mat3 expected_rotation =
      kWorldFromBody0.RotationMatrix() * kBodyFromCam0.RotationMatrix();
  EXPECT_NEAR((at_sample.RotationMatrix() - expected_rotation).norm(), 0.0,
              kPoseTol);
  EXPECT_EQ(sequence.frames[0].world_from_cam.translation,
            at_sample.translation);

  // Midway: the body interpolated (half the translation, half the turn),
  // then T_BS; the stamps near 1.4e9 s carry 2.4e-7 s of rounding.
  const SE3 world_from_body_mid = TurnedAboutZ(0.75 * M_PI, Vec3(1.01, 2, 3));
  const SE3 expected_mid = world_from_body_mid * kBodyFromCam0;
  const SE3& mid = sequence.groundtruth[1].world_from_cam;
  EXPECT_NEAR((mid.translation - expected_mid.translation).norm(), 0.0,
              kEpochStampTol);
  EXPECT_NEAR(AngleBetween(mid, expected_mid), 0.0, kEpochStampTol);
  EXPECT_EQ(sequence.groundtruth[1].timestamp, 1e-9 * (kT0 + 5000000));
}

TEST(EurocSequence, StartsFromTheUsersPosesWithoutGroundTruth) {
  EurocFolder euroc;
  euroc.Write({kT0, kT0 + 50000000}, TwoSampleGroundtruth());
  const std::string poses = euroc.File("../cam0.tum");
  WriteText(poses,
            TumLine(FormatFixed(1e-9 * kT0), TurnedAboutZ(0, Vec3(5, 0, 0))) +
                TumLine(FormatFixed(1e-9 * (kT0 + 50000000)),
                        TurnedAboutZ(0, Vec3(6, 0, 0))));
  const Sequence sequence = euroc.Read(poses);
  ASSERT_EQ(sequence.frames.size(), 2u);
  EXPECT_EQ(sequence.frames[1].world_from_cam.translation, Vec3(6, 0, 0));
  EXPECT_EQ(sequence.frames[1].depth,
            euroc.File("cam1/data/" + std::to_string(kT0 + 50000000) + ".png"));
  // The ground truth covers only the first image.
  EXPECT_EQ(sequence.groundtruth.size(), 1u);

  fs::remove_all(euroc.File("state_groundtruth_estimate0"));
  EXPECT_TRUE(euroc.Read(poses).groundtruth.empty());
  EXPECT_TRUE(
      Mentions(ErrorOf([&] { euroc.Read(); }), euroc.groundtruth_file()));
}

TEST(EurocSequence, RejectsAMissingFileNamingIt) {
  for (const char* name : {"cam0/sensor.yaml", "cam1/sensor.yaml",
                           "cam0/data.csv", "cam1/data.csv"}) {
    EurocFolder euroc;
    euroc.Write({kT0}, TwoSampleGroundtruth());
    fs::remove(euroc.File(name));
    EXPECT_TRUE(Mentions(ErrorOf([&] { euroc.Read(); }), euroc.File(name)))
        << name;
  }
  const ScopedTempDir empty(kTempPrefix);
  EXPECT_TRUE(Mentions(ErrorOf([&] {
                         ReadEurocSequence(empty.File("mav0"), "",
                                           EurocSequenceOptions(),
                                           AssociationOptions());
                       }),
                       empty.File("mav0")));
}

TEST(EurocSequence, RejectsAListedImageThatDoesNotExist) {
  EurocFolder euroc;
  euroc.Write({kT0, kT0 + 5000000}, TwoSampleGroundtruth());
  fs::remove(euroc.File("cam1/data/" + std::to_string(kT0 + 5000000) + ".png"));
  const std::string message = ErrorOf([&] { euroc.Read(); });
  EXPECT_TRUE(Mentions(message, euroc.File("cam1/data.csv") + ":3:"));
  EXPECT_TRUE(Mentions(message, "'filename'"));
}

TEST(EurocSequence, RejectsMalformedRowsNamingTheLine) {
  EurocFolder euroc;
  euroc.Write({kT0}, TwoSampleGroundtruth());
  WriteText(euroc.File("cam0/data.csv"),
            "#timestamp [ns],filename\n1403715273.26,x.png\n");
  std::string message = ErrorOf([&] { euroc.Read(); });
  EXPECT_TRUE(Mentions(message, euroc.File("cam0/data.csv") + ":2:"));
  EXPECT_TRUE(Mentions(message, "'timestamp'"));

  euroc.Write({kT0}, TwoSampleGroundtruth() + "1403715273272142976,1,2,3\n");
  message = ErrorOf([&] { euroc.Read(); });
  EXPECT_TRUE(Mentions(message, euroc.groundtruth_file() + ":4:"));

  euroc.Write({kT0}, GroundtruthRow(kT0, kWorldFromBody0) +
                         "1403715273272142976,1,2,3,2,0,0,0,0,0,0,0,0,0,0,0,"
                         "0\n");
  message = ErrorOf([&] { euroc.Read(); });
  EXPECT_TRUE(Mentions(message, euroc.groundtruth_file() + ":3:"));
  EXPECT_TRUE(Mentions(message, "quaternion norm"));
}

TEST(EurocSequence, RejectsGroundTruthThatCoversNoImage) {
  EurocFolder euroc;
  euroc.Write({kT0 + 1000000000}, TwoSampleGroundtruth());
  EXPECT_TRUE(
      Mentions(ErrorOf([&] { euroc.Read(); }), euroc.groundtruth_file()));
}

TEST(EurocSequence, RejectsALeftImageWithoutARightOne) {
  EurocFolder euroc;
  euroc.Write({kT0, kT0 + 5000000}, TwoSampleGroundtruth());
  WriteText(euroc.File("cam1/data.csv"),
            std::to_string(kT0) + "," + std::to_string(kT0) + ".png\n");
  const std::string message = ErrorOf([&] { euroc.Read(); });
  EXPECT_TRUE(Mentions(
      message,
      euroc.File("cam0/data/" + std::to_string(kT0 + 5000000) + ".png")));
  EXPECT_TRUE(Mentions(message, euroc.File("cam1/data.csv")));
}

}  // namespace
}  // namespace importer
}  // namespace dpba
