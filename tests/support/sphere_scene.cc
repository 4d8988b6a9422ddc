#include "tests/support/sphere_scene.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <opencv2/core.hpp>

namespace dpba {
namespace test_support {

double RayToSphere(const Vec3& origin, const Vec3& direction, double radius) {
  const double b = origin.dot(direction);
  const double c = origin.squaredNorm() - radius * radius;
  return -b + std::sqrt(b * b - c);
}

Image RenderSphere(const Camera& camera, const FrameParameters& frame,
                   double radius, const SphereTexture& texture,
                   PixelDepth depth) {
  const SE3 world_from_cam = CamFromWorld(frame).Inverse();
  const double gain = std::exp(frame[7]);
  cv::Mat mat(camera.height(), camera.width(),
              depth == PixelDepth::k16Bit ? CV_16UC1 : CV_8UC1);
  for (int y = 0; y < camera.height(); ++y) {
    for (int x = 0; x < camera.width(); ++x) {
      Vec3 bearing;
      double value = 128.0;
      if (camera.Unproject(Vec2(x, y), &bearing)) {
        const Vec3 direction = world_from_cam.rotation * bearing;
        const Vec3& origin = world_from_cam.translation;
        const Vec3 x_world =
            origin + RayToSphere(origin, direction, radius) * direction;
        value = gain * texture(x_world) + frame[8];
      }
      const double clamped = std::clamp(value, 0.0, 255.0);
      if (depth == PixelDepth::k16Bit) {
        mat.at<uint16_t>(y, x) =
            static_cast<uint16_t>(std::lround(clamped * 65535.0 / 255.0));
      } else {
        mat.at<uint8_t>(y, x) = static_cast<uint8_t>(std::lround(clamped));
      }
    }
  }
  return Image(mat);
}

}  // namespace test_support
}  // namespace dpba
