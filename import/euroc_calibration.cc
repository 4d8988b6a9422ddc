#include "import/euroc_calibration.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common/map/map_io.h"
#include "common/util/error.h"
#include "common/util/options.h"
#include "common/util/yaml_file.h"

namespace dpba {
namespace importer {
namespace {

// The EuRoC files give T_BS to 12 digits; a rotation part further from
// orthonormal than this is a corrupt file.
constexpr double kMaxRotationError = 1e-6;
constexpr char kPinhole[] = "pinhole";
constexpr char kRadTan[] = "radial-tangential";

// Throws InputError unless root[key] is the scalar `expected`.
void RequireName(const YAML::Node& root, const char* key, const char* expected,
                 const std::string& file) {
  const YAML::Node node = RequiredKey(root, key, file, "");
  std::string name;
  ReadYamlScalar(node, file, key, &name);
  if (name != expected) {
    ThrowInputError(file, YamlLine(node), key,
                    "unknown value '" + name + "' (expected " + expected + ")");
  }
}

SE3 ReadTransform(const YAML::Node& root, const std::string& file) {
  const YAML::Node node = RequiredKey(root, "T_BS", file, "");
  CheckMapping(node, file, "T_BS");
  for (const char* key : {"rows", "cols"}) {
    const YAML::Node size_node = RequiredKey(node, key, file, "T_BS.");
    int size = 0;
    ReadYamlScalar(size_node, file, std::string("T_BS.") + key, &size);
    if (size != 4) {
      ThrowInputError(file, YamlLine(size_node), std::string("T_BS.") + key,
                      "expected 4, got " + std::to_string(size));
    }
  }
  const YAML::Node data_node = RequiredKey(node, "data", file, "T_BS.");
  const std::vector<double> m = ReadNumbers(data_node, file, "T_BS.data", 16);
  Mat3 rotation;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) rotation(r, c) = m[4 * r + c];
  }
  const double error = (rotation.transpose() * rotation - Mat3::Identity())
                           .cwiseAbs()
                           .maxCoeff();
  if (error > kMaxRotationError || rotation.determinant() < 0.0) {
    ThrowInputError(file, YamlLine(data_node), "T_BS.data",
                    "the upper-left 3x3 block is not a rotation");
  }
  if (m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0) {
    ThrowInputError(file, YamlLine(data_node), "T_BS.data",
                    "the last row must be [0, 0, 0, 1]");
  }
  return SE3(Quat(rotation), Vec3(m[3], m[7], m[11]));
}

}  // namespace

EurocCamera ReadEurocCamera(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  CheckMapping(root, path, "sensor.yaml");
  const YAML::Node resolution_node = RequiredKey(root, "resolution", path, "");
  const std::vector<double> resolution =
      ReadNumbers(resolution_node, path, "resolution", 2);
  for (double size : resolution) {
    if (size <= 0.0 || size != std::floor(size) ||
        size > std::numeric_limits<int>::max()) {
      ThrowInputError(path, YamlLine(resolution_node), "resolution",
                      "expected two positive integers [width, height] of "
                      "at most " +
                          std::to_string(std::numeric_limits<int>::max()));
    }
  }
  const YAML::Node intrinsics_node = RequiredKey(root, "intrinsics", path, "");
  const std::vector<double> intrinsics =
      ReadNumbers(intrinsics_node, path, "intrinsics", 4);
  RequireName(root, "camera_model", kPinhole, path);
  RequireName(root, "distortion_model", kRadTan, path);
  const std::vector<double> distortion = ReadDistortion(
      root, path, "", "distortion_coefficients", CameraModel::kRadTan);
  EurocCamera result;
  try {
    result.camera =
        Camera(CameraModel::kRadTan, static_cast<int>(resolution[0]),
               static_cast<int>(resolution[1]),
               {intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3]},
               distortion);
  } catch (const std::invalid_argument& e) {  // counts are checked above
    ThrowInputError(path, YamlLine(intrinsics_node), "intrinsics", e.what());
  }
  result.body_from_sensor = ReadTransform(root, path);
  return result;
}

EurocCamera ReadCalibration(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  if (root.IsMap() && root["camera"]) {
    EurocCamera result;
    result.camera = ReadCameraBlock(path);
    return result;
  }
  return ReadEurocCamera(path);
}

SE3 RightFromLeft(const EurocCamera& left, const std::string& left_path,
                  const EurocCamera& right, const std::string& right_path) {
  for (const auto& [camera, path] :
       {std::pair{&left, &left_path}, std::pair{&right, &right_path}}) {
    if (!camera->body_from_sensor) {
      ThrowInputError(*path, 0, "T_BS",
                      "a stereo pair needs each camera's EuRoC sensor.yaml "
                      "with its T_BS (a map.yaml camera block has none)");
    }
  }
  return right.body_from_sensor->Inverse() * *left.body_from_sensor;
}

}  // namespace importer
}  // namespace dpba
