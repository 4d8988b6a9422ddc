#include "tests/support/cameras.h"

#include <stdexcept>

namespace dpba {
namespace test_support {

Camera MakeCamera(CameraModel model) {
  switch (model) {
    case CameraModel::kPinhole:
      return Camera(CameraModel::kPinhole, 752, 480,
                    {458.654, 457.296, 367.215, 248.375}, {});
    case CameraModel::kRadTan:  // EuRoC cam0
      return Camera(CameraModel::kRadTan, 752, 480,
                    {458.654, 457.296, 367.215, 248.375},
                    {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
    case CameraModel::kKannalaBrandt:
      return Camera(CameraModel::kKannalaBrandt, 752, 480,
                    {380.0, 380.0, 376.0, 240.0},
                    {0.0045, 0.0034, -0.0026, 0.0004});
  }
  throw std::logic_error("MakeCamera: unknown camera model");
}

}  // namespace test_support
}  // namespace dpba
