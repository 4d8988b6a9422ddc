// Checks of the generator's options and the presets.
#include <cmath>
#include <string>
#include <vector>

#include "common/synth/scene_generator.h"
#include "common/util/error.h"
#include "common/util/options.h"

namespace dpba {
namespace synth {
namespace {

// The path keeps this distance to the walls, floor and ceiling, m.
constexpr double kWallMargin = 0.3;

}  // namespace

bool SynthCameraOptions::Check(std::string* why) const {
  if (!CheckField(width >= 16 && width <= 8192, "width", "in [16, 8192]", width,
                  why) ||
      !CheckField(height >= 16 && height <= 8192, "height", "in [16, 8192]",
                  height, why) ||
      !CheckField(intrinsics.size() == 4, "intrinsics",
                  "a list of 4 entries (fx, fy, cx, cy)", intrinsics, why)) {
    return false;
  }
  try {
    ToCamera();
  } catch (const std::invalid_argument& e) {
    *why = e.what();
    return false;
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
  return CheckField(num_keyframes >= 2 && num_keyframes <= 1000000,
                    "num_keyframes", "in [2, 1e6]", num_keyframes, why) &&
         CheckField(num_laps >= 1 && num_laps <= 100, "num_laps", "in [1, 100]",
                    num_laps, why) &&
         CheckField(center.size() == 2, "center", "a list of 2 entries (x, y)",
                    center, why) &&
         CheckField(radii.size() == 2, "radii", "a list of 2 entries (x, y)",
                    radii, why) &&
         CheckField(radii[0] > 0.0 && radii[1] > 0.0, "radii",
                    "> 0 in both entries", radii, why) &&
         CheckField(height_cycles >= 0, "height_cycles", ">= 0", height_cycles,
                    why) &&
         CheckField(yaw_cycles >= 0, "yaw_cycles", ">= 0", yaw_cycles, why) &&
         CheckField(yaw_turns == 0 || yaw_turns == 1, "yaw_turns", "0 or 1",
                    yaw_turns, why) &&
         CheckField(lap_radius_change >= 0.0, "lap_radius_change", ">= 0",
                    lap_radius_change, why) &&
         CheckFields(
             lap_radius_change * num_laps <= 0.5,
             {{"lap_radius_change", lap_radius_change}, {"num_laps", num_laps}},
             "lap_radius_change * num_laps <= 0.5", why) &&
         CheckField(rotation_weight >= 0.0, "rotation_weight", ">= 0",
                    rotation_weight, why) &&
         CheckField(keyframe_interval > 0.02, "keyframe_interval",
                    "> 0.02 s (ground-truth pairing)", keyframe_interval,
                    why) &&
         CheckField(start_time >= 0.0, "start_time", ">= 0", start_time, why);
}

bool ImagingOptions::Check(std::string* why) const {
  return CheckField(supersampling >= 1 && supersampling <= 8, "supersampling",
                    "in [1, 8]", supersampling, why) &&
         CheckField(noise_sigma >= 0.0, "noise_sigma", ">= 0", noise_sigma,
                    why) &&
         CheckField(blur >= 0.0 && blur <= 10.0, "blur", "in [0, 10]", blur,
                    why) &&
         CheckField(exposure_amplitude >= 0.0 && exposure_amplitude <= 1.0,
                    "exposure_amplitude", "in [0, 1]", exposure_amplitude,
                    why) &&
         CheckField(offset_amplitude >= 0.0 && offset_amplitude <= 50.0,
                    "offset_amplitude", "in [0, 50]", offset_amplitude, why) &&
         CheckField(exposure_period > 0.0, "exposure_period", "> 0",
                    exposure_period, why) &&
         CheckField(offset_period > 0.0, "offset_period", "> 0", offset_period,
                    why);
}

bool ObservationOptions::Check(std::string* why) const {
  return CheckField(window_size >= 2 && window_size <= 1000, "window_size",
                    "in [2, 1000]", window_size, why) &&
         CheckField(margin >= 1.0, "margin", ">= 1", margin, why) &&
         CheckField(occlusion_tolerance > 0.0 && occlusion_tolerance < 0.5,
                    "occlusion_tolerance", "in (0, 0.5)", occlusion_tolerance,
                    why) &&
         CheckField(max_scale_change >= 1.0, "max_scale_change", ">= 1",
                    max_scale_change, why) &&
         CheckField(max_view_angle_deg > 0.0 && max_view_angle_deg <= 180.0,
                    "max_view_angle_deg", "in (0, 180]", max_view_angle_deg,
                    why) &&
         CheckField(pattern_depth_tolerance > 0.0, "pattern_depth_tolerance",
                    "> 0", pattern_depth_tolerance, why) &&
         CheckField(max_pattern_error_px > 0.0, "max_pattern_error_px", "> 0",
                    max_pattern_error_px, why) &&
         CheckField(max_residual_rms > 0.0, "max_residual_rms", "> 0",
                    max_residual_rms, why);
}

bool DriftOptions::Check(std::string* why) const {
  return Odometry().Check(why) &&
         CheckField(inv_dist_sigma >= 0.0 && inv_dist_sigma <= 1.0,
                    "inv_dist_sigma", "in [0, 1]", inv_dist_sigma, why) &&
         CheckField(a_sigma >= 0.0, "a_sigma", ">= 0", a_sigma, why) &&
         CheckField(b_sigma >= 0.0, "b_sigma", ">= 0", b_sigma, why);
}

OdometryDriftOptions DriftOptions::Odometry() const {
  OdometryDriftOptions odometry;
  odometry.rotation_sigma_deg = rotation_sigma_deg;
  odometry.translation_sigma = translation_sigma;
  odometry.scale_sigma = scale_sigma;
  odometry.frame_rotation_sigma_deg = frame_rotation_sigma_deg;
  odometry.frame_translation_sigma = frame_translation_sigma;
  return odometry;
}

bool LoopOptions::Check(std::string* why) const {
  return CheckField(max_distance > 0.0, "max_distance", "> 0", max_distance,
                    why) &&
         CheckField(max_angle_deg > 0.0 && max_angle_deg <= 180.0,
                    "max_angle_deg", "in (0, 180]", max_angle_deg, why) &&
         CheckField(min_separation >= 1, "min_separation", ">= 1",
                    min_separation, why) &&
         CheckField(rotation_sigma_deg >= 0.0, "rotation_sigma_deg", ">= 0",
                    rotation_sigma_deg, why) &&
         CheckField(translation_sigma >= 0.0, "translation_sigma", ">= 0",
                    translation_sigma, why) &&
         CheckField(scale_sigma >= 0.0, "scale_sigma", ">= 0", scale_sigma,
                    why);
}

bool SceneGeneratorOptions::Check(std::string* why) const {
  if (!CheckField(seed >= 0, "seed", ">= 0", seed, why) || !camera.Check(why) ||
      !scene.Check(why) || !path.Check(why) || !imaging.Check(why) ||
      !points.Check(why) || !observations.Check(why) || !drift.Check(why) ||
      !loops.Check(why)) {
    return false;
  }
  // The path must stay inside the room.
  for (int i = 0; i < 2; ++i) {
    if (!CheckFields(!(std::abs(path.center[i]) + path.radii[i] + kWallMargin >
                       0.5 * scene.room_size[i]),
                     {{"path.center", path.center},
                      {"path.radii", path.radii},
                      {"scene.room_size", scene.room_size}},
                     std::string("|path.center| + path.radii + 0.3 m <= "
                                 "scene.room_size / 2 along ") +
                         (i == 0 ? "x" : "y") + " (the path inside the room)",
                     why)) {
      return false;
    }
  }
  const double z_lo = path.height - std::abs(path.height_amplitude) -
                      std::max(0.0, -path.lap_height_change * path.num_laps);
  const double z_hi = path.height + std::abs(path.height_amplitude) +
                      std::max(0.0, path.lap_height_change * path.num_laps);
  return CheckFields(
      !(z_lo < kWallMargin || z_hi > scene.room_size[2] - kWallMargin),
      {{"path.height", path.height},
       {"path.height_amplitude", path.height_amplitude},
       {"path.lap_height_change", path.lap_height_change},
       {"path.num_laps", path.num_laps},
       {"scene.room_size", scene.room_size}},
      "the camera height (path.height +- path.height_amplitude, plus "
      "path.lap_height_change per lap) within [0.3 m, room height - 0.3 m]",
      why);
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
