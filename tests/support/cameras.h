// The cameras of the tests and benchmarks: one EuRoC-like 752x480 camera
// per model.
#pragma once

#include "common/geometry/camera.h"

namespace dpba {
namespace test_support {

// Every camera model, for tests that run once per model.
inline constexpr CameraModel kCameraModels[] = {
    CameraModel::kPinhole, CameraModel::kRadTan, CameraModel::kKannalaBrandt};

// 752x480: pinhole with EuRoC cam0's intrinsics, radtan as EuRoC cam0
// (intrinsics and distortion), Kannala-Brandt as a fisheye of that size.
Camera MakeCamera(CameraModel model);

}  // namespace test_support
}  // namespace dpba
