#include "import/keyframe_selection.h"

#include <algorithm>
#include <cmath>

#include "common/util/options.h"

namespace dpba {
namespace importer {
namespace {

// DSO normalises its flow weights by the width plus height of the image.
constexpr double kReferenceImageSize = 640.0 + 480.0;
// Points within this many px of the border do not sample the brightness.
constexpr double kBrightnessMargin = 2.0;
// Grey levels below which a host pixel is too dark for a ratio.
constexpr float kMinIntensity = 1.0f;

}  // namespace

bool KeyframeSelectionOptions::Check(std::string* why) const {
  return CheckField(every >= 0, "every", ">= 0", every, why) &&
         CheckField(max_translation_flow_px > 0.0, "max_translation_flow_px",
                    "> 0", max_translation_flow_px, why) &&
         CheckField(max_flow_px > 0.0, "max_flow_px", "> 0", max_flow_px,
                    why) &&
         CheckField(max_log_brightness_change > 0.0,
                    "max_log_brightness_change", "> 0",
                    max_log_brightness_change, why);
}

FrameMotion MeasureMotion(const KeyframeReference& reference,
                          const SE3& cam_from_world, const Image& image,
                          const Camera& camera) {
  const SE3 cam_from_reference =
      cam_from_world * reference.cam_from_world.Inverse();
  double sum_flow2 = 0.0;
  double sum_translation_flow2 = 0.0;
  std::vector<double> ratios;
  FrameMotion motion;
  for (size_t k = 0; k < reference.uv.size(); ++k) {
    const Vec3& point = reference.point_cam[k];
    Vec2 uv;
    Vec2 uv_translated;
    // The flow without rotation moves the point by the translation alone.
    if (!camera.Project(cam_from_reference * point, &uv) ||
        !camera.Project(point + cam_from_reference.translation,
                        &uv_translated)) {
      continue;
    }
    ++motion.num_points;
    sum_flow2 += (uv - reference.uv[k]).squaredNorm();
    sum_translation_flow2 += (uv_translated - reference.uv[k]).squaredNorm();
    if (reference.intensity[k] >= kMinIntensity &&
        image.InBounds(uv.x(), uv.y(), kBrightnessMargin)) {
      ratios.push_back(image.InterpolateIntensity(
                           uv.x(), uv.y(), ImageInterpolation::kBilinear) /
                       reference.intensity[k]);
    }
  }
  if (motion.num_points > 0) {
    motion.flow_px = std::sqrt(sum_flow2 / motion.num_points);
    motion.translation_flow_px =
        std::sqrt(sum_translation_flow2 / motion.num_points);
  }
  const auto middle = ratios.begin() + ratios.size() / 2;
  std::nth_element(ratios.begin(), middle, ratios.end());
  if (!ratios.empty() && *middle > 0.0) {
    motion.log_brightness_change = std::log(*middle);
  }
  return motion;
}

bool PassesKeyframeThreshold(const FrameMotion& motion,
                             const KeyframeSelectionOptions& options,
                             const Camera& camera) {
  if (motion.num_points == 0) return true;
  const double to_reference =
      kReferenceImageSize / (camera.width() + camera.height());
  return to_reference *
                 (motion.translation_flow_px / options.max_translation_flow_px +
                  motion.flow_px / options.max_flow_px) +
             std::abs(motion.log_brightness_change) /
                 options.max_log_brightness_change >
         1.0;
}

}  // namespace importer
}  // namespace dpba
