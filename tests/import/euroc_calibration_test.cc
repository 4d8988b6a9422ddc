#include "import/euroc_calibration.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/util/error.h"
#include "tests/support/check_message.h"
#include "tests/support/euroc_data.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace importer {
namespace {

using test_support::kEurocDir;
using test_support::NamesField;
using test_support::ScopedTempDir;

// Baseline of the EuRoC stereo rig, m (README of the data: about 0.11 m).
constexpr double kEurocBaseline = 0.11;
constexpr double kEurocBaselineTol = 0.005;
constexpr double kExactTol = 1e-12;

// EuRoC V1_01 cam0's sensor.yaml, as published.
const char kGoodSensor[] = R"(%YAML:1.0
sensor_type: camera
comment: VI-Sensor cam0 (MT9M034)
T_BS:
  cols: 4
  rows: 4
  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,
        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
         0.0, 0.0, 0.0, 1.0]
rate_hz: 20
resolution: [752, 480]
camera_model: pinhole
intrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv
distortion_model: radial-tangential
distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
)";

std::string Replace(std::string text, const std::string& from,
                    const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string Write(const ScopedTempDir& dir, const std::string& content) {
  const std::string path = dir.File("sensor.yaml");
  std::ofstream(path) << content;
  return path;
}

TEST(EurocCalibration, ReadsTheSensorFile) {
  ScopedTempDir dir("euroc_calibration_test");
  const EurocCamera euroc = ReadEurocCamera(Write(dir, kGoodSensor));
  const Camera& camera = euroc.camera;
  EXPECT_EQ(camera.model(), CameraModel::kRadTan);
  EXPECT_EQ(camera.width(), 752);
  EXPECT_EQ(camera.height(), 480);
  EXPECT_EQ(camera.intrinsics()[0], 458.654);
  EXPECT_EQ(camera.intrinsics()[3], 248.375);
  ASSERT_EQ(camera.distortion().size(), 4u);
  EXPECT_EQ(camera.distortion()[0], -0.28340811);
  EXPECT_EQ(camera.distortion()[3], 1.76187114e-05);
  ASSERT_TRUE(euroc.body_from_sensor);
  const Vec3 t = euroc.body_from_sensor->translation;
  EXPECT_EQ(t, Vec3(-0.0216401454975, -0.064676986768, 0.00981073058949));
  const Mat3 r = euroc.body_from_sensor->RotationMatrix();
  EXPECT_NEAR(r(0, 1), -0.999880929698, kExactTol);
  EXPECT_NEAR(r(2, 0), -0.0257744366974, kExactTol);
}

TEST(EurocCalibration, TakesFourOrFiveDistortionCoefficients) {
  ScopedTempDir dir("euroc_calibration_test");
  const EurocCamera euroc = ReadEurocCamera(Write(
      dir, Replace(kGoodSensor, "1.76187114e-05]", "1.76187114e-05, 0.01]")));
  ASSERT_EQ(euroc.camera.distortion().size(), 5u);
  EXPECT_EQ(euroc.camera.distortion()[4], 0.01);
  const std::string six = Write(
      dir, Replace(kGoodSensor, "1.76187114e-05]", "1.76187114e-05, 0.01, 0]"));
  try {
    ReadEurocCamera(six);
    ADD_FAILURE() << "accepted 6 coefficients";
  } catch (const InputError& e) {
    EXPECT_EQ(e.what(),
              FormatInputError(six, 16, "distortion_coefficients",
                               "camera model radtan takes 4 or 5 distortion "
                               "coefficients, got 6"));
  }
}

TEST(EurocCalibration, RejectsBadFieldsNamingFileAndField) {
  struct Case {
    std::string from, to, field;
  };
  const std::vector<Case> cases = {
      {"resolution: [752, 480]", "", "resolution"},
      {"resolution: [752, 480]", "resolution: [752]", "resolution"},
      {"resolution: [752, 480]", "resolution: [752, -480]", "resolution"},
      {"resolution: [752, 480]", "resolution: [1e12, 480]", "resolution"},
      {"intrinsics: [458.654,", "intrinsics: [abc,", "intrinsics[0]"},
      {"intrinsics: [458.654,", "intrinsics: [", "intrinsics"},
      {"intrinsics: [458.654,", "intrinsics: [-458.654,", "intrinsics"},
      {"distortion_model: radial-tangential", "distortion_model: equidistant",
       "distortion_model"},
      {"distortion_model: radial-tangential", "", "distortion_model"},
      {"camera_model: pinhole", "camera_model: omni", "camera_model"},
      {"distortion_coefficients: [-0.28340811,", "distortion_coefficients: [",
       "distortion_coefficients"},
      {"0.00019359, 1.76187114e-05]", "0.00019359]", "distortion_coefficients"},
      {"T_BS:", "T_XX:", "T_BS"},
      {"rows: 4", "rows: 3", "T_BS.rows"},
      {"0.0, 0.0, 0.0, 1.0]", "0.0, 0.0, 0.0]", "T_BS.data"},
      {"0.0, 0.0, 0.0, 1.0]", "0.0, 0.0, 1.0, 1.0]", "T_BS.data"},
      {"0.0148655429818,", "0.5,", "T_BS.data"},
  };
  ScopedTempDir dir("euroc_calibration_test");
  for (const Case& c : cases) {
    const std::string path = Write(dir, Replace(kGoodSensor, c.from, c.to));
    try {
      ReadEurocCamera(path);
      ADD_FAILURE() << "accepted: " << c.to;
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(path + ":", 0), 0u) << message;
      EXPECT_TRUE(NamesField(message, c.field)) << c.to;
    }
  }
  EXPECT_THROW(ReadEurocCamera(dir.File("missing.yaml")), InputError);
}

// A map.yaml camera block is a calibration too, of any model, without T_BS:
// enough for depth images, not for a stereo pair.
TEST(EurocCalibration, ReadsAMapCameraBlockWithoutExtrinsics) {
  ScopedTempDir dir("euroc_calibration_test");
  const std::string map_camera = Write(dir, R"(camera:
  model: pinhole
  width: 640
  height: 480
  intrinsics: [525.0, 525.0, 319.5, 239.5]
  distortion: []
)");
  const EurocCamera block = ReadCalibration(map_camera);
  EXPECT_EQ(block.camera.model(), CameraModel::kPinhole);
  EXPECT_EQ(block.camera.width(), 640);
  EXPECT_EQ(block.camera.intrinsics()[0], 525.0);
  EXPECT_FALSE(block.body_from_sensor);
  ScopedTempDir sensor_dir("euroc_calibration_test");
  const std::string sensor = Write(sensor_dir, kGoodSensor);
  const EurocCamera euroc = ReadCalibration(sensor);
  EXPECT_EQ(euroc.camera.model(), CameraModel::kRadTan);
  EXPECT_TRUE(euroc.body_from_sensor);
  try {
    RightFromLeft(block, map_camera, euroc, sensor);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(map_camera), std::string::npos)
        << e.what();
    EXPECT_EQ(std::string(e.what()).find(sensor), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("T_BS"), std::string::npos);
  }
}

TEST(EurocCalibration, StereoExtrinsicOfTheEurocRig) {
  DPBA_SKIP_WITHOUT_EUROC_DATA();
  const EurocCamera left =
      ReadEurocCamera((kEurocDir / "cam0" / "sensor.yaml").string());
  const EurocCamera right =
      ReadEurocCamera((kEurocDir / "cam1" / "sensor.yaml").string());
  const SE3 right_from_left = RightFromLeft(left, "cam0", right, "cam1");
  EXPECT_NEAR(right_from_left.translation.norm(), kEurocBaseline,
              kEurocBaselineTol);
  // cam1 sits to the right of cam0 (+x of cam0): cam0's centre is at -x in
  // cam1.
  EXPECT_LT(right_from_left.translation.x(), -0.1);
}

}  // namespace
}  // namespace importer
}  // namespace dpba
