// A textured sphere about the world origin, seen from inside and rendered
// with the brightness model of eq. (2): the images of the photometric
// residual tests and of the residual throughput benchmark.
#pragma once

#include <functional>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "common/geometry/image.h"
#include "common/photometric/frame_manifold.h"

namespace dpba {
namespace test_support {

// The texture's grey level at a world point on the sphere.
using SphereTexture = std::function<double(const Vec3& x_world)>;

// Distance along the unit ray `direction` from `origin`, inside the sphere
// of `radius` about the world origin, to the sphere.
double RayToSphere(const Vec3& origin, const Vec3& direction, double radius);

enum class PixelDepth { k8Bit, k16Bit };

// The sphere seen by `frame`: I = exp(a) texture + b (eq. 2) at every pixel
// that unprojects, 128 elsewhere, clamped to [0, 255]. Stored as 8-bit grey
// or, to keep the quantisation far below the residual scale, as 16-bit grey
// scaled by 65535 / 255.
Image RenderSphere(const Camera& camera, const FrameParameters& frame,
                   double radius, const SphereTexture& texture,
                   PixelDepth depth);

}  // namespace test_support
}  // namespace dpba
