// The calibration of one EuRoC MAV camera (Burri et al., IJRR 2016): its
// `sensor.yaml` with the image size, pinhole intrinsics, radial-tangential
// distortion and T_BS, the sensor-to-body transform.
#pragma once

#include <string>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"

namespace dpba {
namespace importer {

struct EurocCamera {
  Camera camera;         // CameraModel::kRadTan
  SE3 body_from_sensor;  // T_BS
};

// Reads a EuRoC `sensor.yaml` (resolution [w, h], intrinsics [fu, fv, cu,
// cv], distortion_model radial-tangential, distortion_coefficients [k1, k2,
// p1, p2], T_BS as 4x4 row-major `data`). Throws InputError naming the file,
// the line and the field on a missing or malformed field, a wrong count, an
// unknown distortion model or a T_BS that is not a rigid transform.
EurocCamera ReadEurocCamera(const std::string& path);

// cam1_from_cam0 = inv(T_BS_cam1) * T_BS_cam0, the stereo extrinsic.
SE3 RightFromLeft(const EurocCamera& left, const EurocCamera& right);

}  // namespace importer
}  // namespace dpba
