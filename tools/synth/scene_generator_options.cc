// Checks of the generator's options and the presets.
#include <cmath>
#include <string>
#include <vector>

#include "common/util/error.h"
#include "tools/synth/scene_generator.h"

namespace dpba {
namespace synth {
namespace {

// The path keeps this distance to the walls, floor and ceiling, m.
constexpr double kWallMargin = 0.3;

bool Fail(std::string* why, const std::string& message) {
  *why = message;
  return false;
}

}  // namespace

bool SynthCameraOptions::Check(std::string* why) const {
  if (width < 16 || height < 16 || width > 8192 || height > 8192) {
    return Fail(why, "width and height must be in [16, 8192]");
  }
  if (intrinsics.size() != 4) {
    return Fail(why, "intrinsics must have 4 entries (fx, fy, cx, cy)");
  }
  try {
    ToCamera();
  } catch (const std::invalid_argument& e) {
    return Fail(why, e.what());
  }
  return true;
}

Camera SynthCameraOptions::ToCamera() const {
  if (intrinsics.size() != 4) {
    throw std::invalid_argument("intrinsics must have 4 entries");
  }
  return Camera(model, width, height,
                {intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3]},
                distortion);
}

bool PathOptions::Check(std::string* why) const {
  if (num_keyframes < 2 || num_keyframes > 1000000) {
    return Fail(why, "num_keyframes must be in [2, 1e6]");
  }
  if (num_laps < 1 || num_laps > 100)
    return Fail(why, "num_laps must be in [1, 100]");
  if (center.size() != 2 || radii.size() != 2) {
    return Fail(why, "center and radii must have 2 entries (x, y)");
  }
  if (!(radii[0] > 0.0) || !(radii[1] > 0.0))
    return Fail(why, "radii must be > 0");
  if (height_cycles < 0 || yaw_cycles < 0) {
    return Fail(why, "height_cycles and yaw_cycles must be >= 0");
  }
  if (yaw_turns != 0 && yaw_turns != 1)
    return Fail(why, "yaw_turns must be 0 or 1");
  if (!(lap_radius_change >= 0.0 && lap_radius_change * num_laps <= 0.5)) {
    return Fail(why, "lap_radius_change must be >= 0, at most 0.5 / num_laps");
  }
  if (!(rotation_weight >= 0.0))
    return Fail(why, "rotation_weight must be >= 0");
  if (!(keyframe_interval > 0.02)) {
    return Fail(why,
                "keyframe_interval must be > 0.02 s (ground-truth pairing)");
  }
  if (!(start_time >= 0.0)) return Fail(why, "start_time must be >= 0");
  return true;
}

bool ImagingOptions::Check(std::string* why) const {
  if (supersampling < 1 || supersampling > 8) {
    return Fail(why, "supersampling must be in [1, 8]");
  }
  if (!(noise_sigma >= 0.0)) return Fail(why, "noise_sigma must be >= 0");
  if (!(blur >= 0.0 && blur <= 10.0))
    return Fail(why, "blur must be in [0, 10]");
  if (!(exposure_amplitude >= 0.0 && exposure_amplitude <= 1.0)) {
    return Fail(why, "exposure_amplitude must be in [0, 1]");
  }
  if (!(offset_amplitude >= 0.0 && offset_amplitude <= 50.0)) {
    return Fail(why, "offset_amplitude must be in [0, 50]");
  }
  if (!(exposure_period > 0.0) || !(offset_period > 0.0)) {
    return Fail(why, "exposure_period and offset_period must be > 0");
  }
  return true;
}

bool ObservationOptions::Check(std::string* why) const {
  if (window_size < 2 || window_size > 1000) {
    return Fail(why, "window_size must be in [2, 1000]");
  }
  if (!(margin >= 1.0)) return Fail(why, "margin must be >= 1");
  if (!(occlusion_tolerance > 0.0 && occlusion_tolerance < 0.5)) {
    return Fail(why, "occlusion_tolerance must be in (0, 0.5)");
  }
  if (!(max_scale_change >= 1.0))
    return Fail(why, "max_scale_change must be >= 1");
  if (!(max_view_angle_deg > 0.0 && max_view_angle_deg <= 180.0)) {
    return Fail(why, "max_view_angle_deg must be in (0, 180]");
  }
  if (!(pattern_depth_tolerance > 0.0)) {
    return Fail(why, "pattern_depth_tolerance must be > 0");
  }
  if (!(max_pattern_error_px > 0.0)) {
    return Fail(why, "max_pattern_error_px must be > 0");
  }
  if (!(max_residual_rms > 0.0))
    return Fail(why, "max_residual_rms must be > 0");
  return true;
}

bool DriftOptions::Check(std::string* why) const {
  for (double sigma : {rotation_sigma_deg, translation_sigma, scale_sigma,
                       inv_dist_sigma, a_sigma, b_sigma}) {
    if (!(sigma >= 0.0)) return Fail(why, "every drift sigma must be >= 0");
  }
  if (rotation_sigma_deg > 10.0 || translation_sigma > 1.0 ||
      scale_sigma > 0.5 || inv_dist_sigma > 1.0) {
    return Fail(why,
                "drift sigmas too large (rotation <= 10 deg, translation <= 1, "
                "scale <= 0.5, inv_dist <= 1)");
  }
  return true;
}

bool LoopOptions::Check(std::string* why) const {
  if (!(max_distance > 0.0)) return Fail(why, "max_distance must be > 0");
  if (!(max_angle_deg > 0.0 && max_angle_deg <= 180.0)) {
    return Fail(why, "max_angle_deg must be in (0, 180]");
  }
  if (min_separation < 1) return Fail(why, "min_separation must be >= 1");
  if (!(rotation_sigma_deg >= 0.0) || !(translation_sigma >= 0.0) ||
      !(scale_sigma >= 0.0)) {
    return Fail(why, "loop noise sigmas must be >= 0");
  }
  return true;
}

bool SceneGeneratorOptions::Check(std::string* why) const {
  if (seed < 0) return Fail(why, "seed must be >= 0");
  if (!camera.Check(why) || !scene.Check(why) || !path.Check(why) ||
      !imaging.Check(why) || !points.Check(why) || !observations.Check(why) ||
      !drift.Check(why) || !loops.Check(why)) {
    return false;
  }
  // The path must stay inside the room.
  for (int i = 0; i < 2; ++i) {
    if (std::abs(path.center[i]) + path.radii[i] + kWallMargin >
        0.5 * scene.room_size[i]) {
      return Fail(why, std::string("path leaves the room along ") +
                           (i == 0 ? "x" : "y") +
                           ": need |center| + radius + 0.3 m <= room_size / 2");
    }
  }
  const double z_lo = path.height - std::abs(path.height_amplitude) -
                      std::max(0.0, -path.lap_height_change * path.num_laps);
  const double z_hi = path.height + std::abs(path.height_amplitude) +
                      std::max(0.0, path.lap_height_change * path.num_laps);
  if (z_lo < kWallMargin || z_hi > scene.room_size[2] - kWallMargin) {
    return Fail(why, "camera height leaves [0.3 m, room height - 0.3 m]");
  }
  return true;
}

std::vector<std::string> PresetNames() { return {"tiny", "small", "euroc"}; }

SceneGeneratorOptions PresetOptions(const std::string& name) {
  SceneGeneratorOptions o;
  if (name == "tiny") {
    o.camera.width = 160;
    o.camera.height = 120;
    o.camera.intrinsics = {100.0, 100.0, 79.5, 59.5};
    o.scene.room_size = {6.0, 6.0, 3.0};
    o.scene.num_boxes = 8;
    o.scene.box_size_min = 0.3;
    o.scene.box_size_max = 1.0;
    o.scene.box_height_max = 1.8;
    o.scene.clearance = 0.4;
    TextureOptions& t = o.scene.texture;
    t.max_wavelength = 1.5;
    t.min_wavelength = 0.1;
    t.blob_cell = 0.7;
    t.detail_cell = 0.3;
    t.edge_width = 0.03;
    t.line_width = 0.05;
    t.tile_size = 0.8;
    t.seam_width = 0.1;
    o.path.num_keyframes = 40;
    o.path.center = {0.0, -1.2};
    o.path.radii = {1.2, 0.6};
    o.path.height_amplitude = 0.2;
    o.path.yaw_turns = 0;
    o.path.yaw_offset_deg = 90.0;
    o.path.yaw_amplitude_deg = 20.0;
    o.path.yaw_cycles = 1;
    o.path.pitch_amplitude_deg = 3.0;
    o.path.roll_amplitude_deg = 2.0;
    o.path.lap_height_change = 0.12;
    o.path.lap_yaw_change_deg = 4.0;
    o.imaging.exposure_period = 16.0;
    o.imaging.offset_period = 25.0;
    o.points.num_points = 120;
    o.drift.rotation_sigma_deg = 0.05;
    o.drift.scale_sigma = 0.01;
    o.loops.max_distance = 0.35;
    o.loops.min_separation = 6;
  } else if (name == "small") {
    o.camera.width = 320;
    o.camera.height = 240;
    o.camera.intrinsics = {170.0, 170.0, 159.5, 119.5};
    o.scene.room_size = {8.0, 6.0, 3.0};
    o.scene.num_boxes = 10;
    TextureOptions& t = o.scene.texture;
    t.min_wavelength = 0.05;
    t.detail_cell = 0.2;
    t.edge_width = 0.015;
    t.line_width = 0.03;
    t.seam_width = 0.06;
    o.path.num_keyframes = 140;
    o.path.radii = {2.2, 1.4};
    o.path.yaw_amplitude_deg = 6.0;
    o.path.yaw_cycles = 3;
    o.imaging.exposure_period = 40.0;
    o.points.num_points = 400;
    o.drift.rotation_sigma_deg = 0.02;
    o.drift.scale_sigma = 0.002;
    o.loops.min_separation = 14;
  } else if (name == "euroc") {
    o.camera.model = CameraModel::kRadTan;
    o.camera.width = 752;
    o.camera.height = 480;
    o.camera.intrinsics = {458.654, 457.296, 367.215, 248.375};
    o.camera.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
    o.scene.room_size = {14.0, 10.0, 4.0};
    o.scene.num_boxes = 16;
    o.scene.box_size_min = 0.4;
    o.scene.box_size_max = 1.6;
    o.scene.box_height_min = 0.4;
    o.scene.box_height_max = 2.5;
    o.scene.clearance = 0.6;
    TextureOptions& t = o.scene.texture;
    t.max_wavelength = 1.5;
    t.min_wavelength = 0.03;
    t.blob_cell = 0.6;
    t.detail_cell = 0.2;
    t.edge_width = 0.008;
    t.line_width = 0.02;
    t.tile_size = 0.8;
    t.seam_width = 0.04;
    o.path.num_keyframes = 700;
    o.path.num_laps = 3;
    o.path.radii = {4.2, 2.6};
    o.path.height = 1.5;
    o.path.height_amplitude = 0.4;
    o.path.yaw_amplitude_deg = 8.0;
    o.path.lap_radius_change = 0.05;
    o.path.lap_height_change = 0.12;
    o.imaging.exposure_period = 120.0;
    o.imaging.offset_period = 200.0;
    o.points.num_points = 1500;
    o.drift.rotation_sigma_deg = 0.01;
    o.drift.scale_sigma = 0.0015;
    o.loops.min_separation = 22;
  } else {
    std::string names;
    for (const std::string& preset : PresetNames()) {
      names += (names.empty() ? "" : ", ") + preset;
    }
    ThrowInputError(
        "command line", 0, "preset",
        "unknown preset '" + name + "' (expected one of: " + names + ")");
  }
  return o;
}

}  // namespace synth
}  // namespace dpba
