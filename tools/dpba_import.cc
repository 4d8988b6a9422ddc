// dpba_import: writes a map directory (docs/map_format.md) from a calibrated
// sequence in the EuRoC layout (tools/import/stereo_map.h), its depth from a
// stereo pair or from depth images registered to the images (TUM RGB-D):
// keyframes with the given poses (or, for tests against ground truth,
// drifted ones: --set drift.*), points with depth, their observations in
// nearby keyframes, and loop closures measured by ORB matching and PnP
// (tools/import/loop_closure.h; --set loops.enabled=false turns them off).
// With --groundtruth it prints the ATE of the written poses.
//
//   dpba_import --images DIR --calibration YAML
//               (--stereo_images DIR --stereo_calibration YAML |
//                --depth_images DIR --depth_scale S)
//               --poses TUM [--groundtruth TUM]
//               --out DIR [--max_points N] [--max_baseline M]
//               [--set key=value ...]
//
// Exit codes: 0 success, 1 bad input (a file, an image, a calibration
// field, an image without a pose) or an unwritable DIR, 2 bad command line
// (including an unknown or invalid --set key).
#include <chrono>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/map/evaluation.h"
#include "common/map/map_io.h"
#include "common/map/observation_graph.h"
#include "common/map/trajectory.h"
#include "common/util/cli.h"
#include "common/util/error.h"
#include "common/util/logging.h"
#include "common/util/options.h"
#include "common/util/timer.h"
#include "tools/import/keyframe_depth.h"
#include "tools/import/stereo_map.h"

int main(int argc, char** argv) {
  dpba::importer::StereoSequence sequence;
  std::string groundtruth;
  std::string out_dir;
  std::vector<std::string> overrides;
  dpba::importer::StereoMapOptions options;
  CLI::App app(
      "Writes a map directory from a calibrated sequence (EuRoC layout) with "
      "stereo images or registered depth images (TUM RGB-D): keyframes at the "
      "given poses, points with depth, observations in nearby keyframes, loop "
      "closures (ORB and PnP). Give either --stereo_images and "
      "--stereo_calibration or --depth_images and --depth_scale.",
      "dpba_import");
  app.add_option("--images", sequence.left_images,
                 "folder of the left images, <timestamp_ns>.png|jpg")
      ->required();
  app.add_option("--calibration", sequence.left_calibration,
                 "the (left) camera: its EuRoC sensor.yaml, or a YAML with a "
                 "map.yaml camera block (any model, no T_BS: depth images "
                 "only)")
      ->required();
  CLI::Option* const stereo_images =
      app.add_option("--stereo_images", sequence.right_images,
                     "folder of the right images, same timestamps");
  CLI::Option* const stereo_calibration =
      app.add_option("--stereo_calibration", sequence.right_calibration,
                     "EuRoC sensor.yaml of the right camera");
  CLI::Option* const depth_images = app.add_option(
      "--depth_images", sequence.depth_images,
      "instead of the stereo pair: folder of depth images registered to the "
      "left ones, same timestamps, 16-bit PNG, z-depth = value / "
      "--depth_scale, 0 = none");
  CLI::Option* const depth_scale =
      app.add_option("--depth_scale", sequence.depth_scale,
                     "depth image value per metre, finite and > 0 (TUM RGB-D: "
                     "5000)");
  app.add_option("--poses", sequence.poses,
                 "TUM trajectory of the left camera (camera-to-world)")
      ->required();
  app.add_option("--groundtruth", groundtruth,
                 "TUM reference trajectory, copied into the map");
  app.add_option("--out", out_dir,
                 "map directory to write (replaced atomically)")
      ->required();
  app.add_option("--max_points", options.points.num_points,
                 "points per keyframe at most, >= 1")
      ->check(dpba::AtLeast(1))
      ->capture_default_str();
  app.add_option("--max_baseline", options.observations.max_baseline,
                 "m, largest distance from a point's host to a target, > 0")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--set", overrides,
                 "override an option, dotted key, e.g. "
                 "stereo.num_disparities=128 (repeatable; keys below)");
  app.footer("\n--set keys, with their defaults:\n" +
             dpba::OptionsHelp(options) +
             "\nThe drift.* keys are for testing the pipeline against ground "
             "truth: a seeded, odometry-like drift of the --poses, a smooth "
             "drift accumulating along the path plus small per-frame noise (no "
             "scale drift: the depth is metric). With all sigmas 0, the "
             "default, the poses are used as given.");
  app.callback([&] {
    const bool stereo = stereo_images->count() > 0 &&
                        stereo_calibration->count() > 0 &&
                        depth_images->count() == 0 && depth_scale->count() == 0;
    const bool rgbd = depth_images->count() > 0 && depth_scale->count() > 0 &&
                      stereo_images->count() == 0 &&
                      stereo_calibration->count() == 0;
    if (!stereo && !rgbd) {
      throw CLI::ValidationError(
          "give exactly one depth source: --stereo_images and "
          "--stereo_calibration, or --depth_images and --depth_scale");
    }
    std::string why;
    if (rgbd && !dpba::importer::CheckDepthScale(sequence.depth_scale, &why)) {
      throw CLI::ValidationError("--depth_scale", why);
    }
    try {
      dpba::ApplyOverrides(overrides, "command line", &options);
    } catch (const dpba::InputError& e) {
      throw CLI::ValidationError(e.what());
    }
  });
  if (const auto exit_code = dpba::ParseCommandLine(&app, argc, argv)) {
    return *exit_code;
  }

  return dpba::RunProgram("dpba_import", [&] {
    dpba::SetupLogging("import", 0, dpba::LoggingOptions());
    dpba::importer::StereoMap stereo =
        dpba::importer::BuildStereoMap(sequence, options);
    dpba::Map& map = stereo.map;
    if (!groundtruth.empty()) map.groundtruth = dpba::ReadTum(groundtruth);
    const auto write_start = std::chrono::steady_clock::now();
    dpba::WriteMap(map, out_dir, &stereo.images);
    const double write_seconds = dpba::SecondsSince(write_start);
    int64_t num_components = 0;
    dpba::ObservationGraph(map).ComponentLabels(&num_components);
    spdlog::info(
        "import: wrote {}: {} keyframes ({} images without a pose skipped), "
        "{} points ({} selected), {} observations, {} connected components",
        out_dir, map.frames.size(), stereo.num_skipped_images,
        map.points.size(), stereo.num_selected, map.observations.size(),
        num_components);
    const dpba::importer::ObservationReport& observed = stereo.observations;
    spdlog::info(
        "import: observations: {} candidates, {} dropped by the target's "
        "depth, {} by the grey level, {} kept without a target depth",
        observed.candidates, observed.rejected_depth,
        observed.rejected_intensity, observed.without_target_depth);
    if (!map.groundtruth.empty()) {
      const dpba::AteOptions ate_options;  // Sim(3) alignment, eq. (14)
      try {
        const dpba::AteResult ate = dpba::ComputeAte(
            map.groundtruth, dpba::FrameTrajectory(map), ate_options);
        spdlog::info(
            "import: ATE of the poses against the ground truth: RMSE {:.4g} m "
            "({}, {} pairs)",
            ate.rmse, dpba::ToString(ate_options.alignment), ate.num_pairs);
      } catch (const std::invalid_argument& e) {
        spdlog::warn("import: no ATE against the ground truth: {}", e.what());
      }
    }
    if (options.loops.enabled) {
      const dpba::importer::LoopReport& loops = stereo.loops;
      spdlog::info(
          "import: loops: {} candidates, {} accepted, {} rejected ({} too few "
          "matches, {} PnP failed, {} too few inliers, {} by the alignment)",
          loops.num_candidates, loops.num_accepted, loops.num_rejected(),
          loops.num_too_few_matches, loops.num_pnp_failed,
          loops.num_too_few_inliers, loops.num_alignment_rejected);
    }
    const dpba::importer::ImportTimes& times = stereo.times;
    spdlog::info(
        "import: times: images {:.2f} s, depth {:.2f} s, points {:.2f} s, "
        "loop features {:.2f} s, observations {:.2f} s, loops {:.2f} s, "
        "writing {:.2f} s",
        times.images, times.depth, times.points, times.loop_features,
        times.observations, times.loops, write_seconds);
    return dpba::kExitSuccess;
  });
}
