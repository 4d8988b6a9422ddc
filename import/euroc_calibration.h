// The calibration of one EuRoC MAV camera (Burri et al., IJRR 2016): its
// `sensor.yaml` with the image size, pinhole intrinsics, radial-tangential
// distortion and T_BS, the sensor-to-body transform.
#pragma once

#include <optional>
#include <string>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"

namespace dpba {
namespace importer {

struct EurocCamera {
  Camera camera;  // CameraModel::kRadTan from a sensor.yaml
  // T_BS; none from a map.yaml camera block (ReadCalibration).
  std::optional<SE3> body_from_sensor;
};

// Reads a EuRoC `sensor.yaml` (resolution [w, h], intrinsics [fu, fv, cu,
// cv], distortion_model radial-tangential, distortion_coefficients [k1, k2,
// p1, p2] or [k1, k2, p1, p2, k3], T_BS as 4x4 row-major `data`). Throws
// InputError naming the file, the line and the field on a missing or malformed
// field, a wrong count, an unknown distortion model or a T_BS that is not a
// rigid transform.
EurocCamera ReadEurocCamera(const std::string& path);

// A camera's calibration from either file: a YAML with a top-level
// `camera:` block in map.yaml's format (docs/map_format.md; any camera
// model, no T_BS) or a EuRoC sensor.yaml (ReadEurocCamera).
EurocCamera ReadCalibration(const std::string& path);

// cam1_from_cam0 = inv(T_BS_cam1) * T_BS_cam0, the stereo extrinsic. Throws
// InputError naming the calibration file (left_path or right_path) that
// has no T_BS.
SE3 RightFromLeft(const EurocCamera& left, const std::string& left_path,
                  const EurocCamera& right, const std::string& right_path);

}  // namespace importer
}  // namespace dpba
