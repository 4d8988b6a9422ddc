#include "common/synth/odometry_drift.h"

#include <cmath>
#include <stdexcept>

#include "common/geometry/random.h"
#include "common/util/options.h"

namespace dpba {
namespace synth {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

}  // namespace

bool OdometryDriftOptions::Check(std::string* why) const {
  return CheckField(rotation_sigma_deg >= 0.0 && rotation_sigma_deg <= 10.0,
                    "rotation_sigma_deg", "in [0, 10]", rotation_sigma_deg,
                    why) &&
         CheckField(translation_sigma >= 0.0 && translation_sigma <= 1.0,
                    "translation_sigma", "in [0, 1]", translation_sigma, why) &&
         CheckField(scale_sigma >= 0.0 && scale_sigma <= 0.5, "scale_sigma",
                    "in [0, 0.5]", scale_sigma, why) &&
         CheckField(frame_rotation_sigma_deg >= 0.0 &&
                        frame_rotation_sigma_deg <= 10.0,
                    "frame_rotation_sigma_deg", "in [0, 10]",
                    frame_rotation_sigma_deg, why) &&
         CheckField(frame_translation_sigma >= 0.0, "frame_translation_sigma",
                    ">= 0", frame_translation_sigma, why);
}

OdometryDrift DriftTrajectory(const std::vector<SE3>& world_from_cam,
                              const OdometryDriftOptions& options,
                              uint64_t seed) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("OdometryDriftOptions: " + why);
  }
  const size_t n = world_from_cam.size();
  OdometryDrift drift;
  if (n == 0) return drift;
  drift.world_from_cam.resize(n);
  drift.scale.resize(n);
  drift.world_from_cam[0] = world_from_cam[0];
  drift.scale[0] = 1.0;
  for (size_t k = 1; k < n; ++k) {
    Rng rng(seed, Stream::kDrift, k);
    const SE3 prev_from_cur =
        world_from_cam[k - 1].Inverse() * world_from_cam[k];
    drift.scale[k] =
        drift.scale[k - 1] * std::exp(options.scale_sigma * rng.Gaussian());
    const Vec3 t_noisy = prev_from_cur.translation +
                         options.translation_sigma *
                             prev_from_cur.translation.norm() * rng.Gaussian3();
    const Quat r_noisy =
        prev_from_cur.rotation *
        ExpSO3(kDegToRad * options.rotation_sigma_deg * rng.Gaussian3());
    const SE3& prev = drift.world_from_cam[k - 1];
    drift.world_from_cam[k] =
        SE3(prev.rotation * r_noisy,
            prev.translation + drift.scale[k] * (prev.rotation * t_noisy));
  }
  // Without per-frame noise the walk's poses stay bit for bit.
  if (options.frame_rotation_sigma_deg == 0.0 &&
      options.frame_translation_sigma == 0.0) {
    return drift;
  }
  for (size_t k = 0; k < n; ++k) {
    Rng rng(seed, Stream::kFrameNoise, k);
    SE3& pose = drift.world_from_cam[k];
    const Vec3 rotation_noise =
        kDegToRad * options.frame_rotation_sigma_deg * rng.Gaussian3();
    const Vec3 centre_noise = options.frame_translation_sigma * rng.Gaussian3();
    pose = SE3(pose.rotation * ExpSO3(rotation_noise),
               pose.translation + centre_noise);
  }
  return drift;
}

bool PoseDriftOptions::Check(std::string* why) const {
  return ToOdometryDrift().Check(why) &&
         CheckField(seed >= 0, "seed", ">= 0", seed, why);
}

bool PoseDriftOptions::Enabled() const {
  return rotation_sigma_deg > 0.0 || translation_sigma > 0.0 ||
         frame_rotation_sigma_deg > 0.0 || frame_translation_sigma > 0.0;
}

OdometryDriftOptions PoseDriftOptions::ToOdometryDrift() const {
  OdometryDriftOptions odometry;
  odometry.rotation_sigma_deg = rotation_sigma_deg;
  odometry.translation_sigma = translation_sigma;
  odometry.frame_rotation_sigma_deg = frame_rotation_sigma_deg;
  odometry.frame_translation_sigma = frame_translation_sigma;
  return odometry;
}

std::vector<SE3> DriftPoses(const std::vector<SE3>& world_from_cam,
                            const PoseDriftOptions& options) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("PoseDriftOptions: " + why);
  }
  return DriftTrajectory(world_from_cam, options.ToOdometryDrift(),
                         static_cast<uint64_t>(options.seed))
      .world_from_cam;
}

}  // namespace synth
}  // namespace dpba
