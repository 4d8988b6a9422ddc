// dpba_import: writes a map directory (docs/map_format.md) from a calibrated
// image sequence (import/): a TUM RGB-D sequence or a EuRoC MAV mav0/ folder
// as published, or folders of <timestamp_ns> images with a TUM trajectory.
// The keyframes are chosen among the images (--set keyframes.*), their
// points take the depth of the stereo pair or the depth images, are
// observed in nearby keyframes, and loop closures are measured by ORB
// matching and PnP (--set loops.enabled=false turns them off). For tests
// against ground truth the starting poses may be drifted (--set drift.*).
// With ground truth it prints the ATE of the written poses.
//
//   dpba_import --tum DIR --calibration YAML [--poses TUM] --out DIR
//   dpba_import --euroc DIR [--poses TUM] --out DIR
//   dpba_import --images DIR --calibration YAML
//               (--stereo_images DIR --stereo_calibration YAML |
//                --depth_images DIR --depth_scale S)
//               --poses TUM [--groundtruth TUM] --out DIR
//   [--max_points N] [--max_baseline M] [--set key=value ...]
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
#include "common/synth/odometry_drift.h"
#include "common/util/cli.h"
#include "common/util/error.h"
#include "common/util/logging.h"
#include "common/util/options.h"
#include "common/util/timer.h"
#include "import/euroc_calibration.h"
#include "import/euroc_sequence.h"
#include "import/image_sequence.h"
#include "import/keyframe_depth.h"
#include "import/map_builder.h"
#include "import/tum_sequence.h"

namespace dpba {
namespace importer {
namespace {

// The --set keys: reading the sequence, building the map, and the drift of
// the starting poses for tests.
struct DpbaImportOptions {
  AssociationOptions association;
  TumSequenceOptions tum;
  EurocSequenceOptions euroc;
  MapBuilderOptions map;
  synth::PoseDriftOptions drift;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("association", &association, "images to poses");
    v("tum", &tum, "a TUM RGB-D sequence (--tum)");
    v("euroc", &euroc, "a EuRoC MAV sequence (--euroc)");
    map.VisitFields(v);
    v("drift", &drift, "drift of the starting poses, for tests");
  }
  bool Check(std::string* why) const {
    return association.Check(why) && tum.Check(why) && euroc.Check(why) &&
           map.Check(why) && drift.Check(why);
  }
};

void LogReport(const ImportedMap& imported, const std::string& out_dir,
               double write_seconds, bool loops_enabled) {
  const Map& map = imported.map;
  int64_t num_components = 0;
  ObservationGraph(map).ComponentLabels(&num_components);
  spdlog::info(
      "import: wrote {}: {} keyframes of {} images, {} points ({} selected), "
      "{} observations ({:.1f} per point), {} connected components",
      out_dir, map.frames.size(), imported.num_images, map.points.size(),
      imported.num_selected, map.observations.size(),
      map.points.empty() ? 0.0
                         : static_cast<double>(map.observations.size()) /
                               static_cast<double>(map.points.size()),
      num_components);
  const ObservationReport& observed = imported.observations;
  spdlog::info(
      "import: observations: {} candidates, {} dropped by the target's "
      "depth, {} by the grey level, {} by the bound per point, {} kept "
      "without a target depth",
      observed.candidates, observed.rejected_depth, observed.rejected_intensity,
      observed.rejected_bound, observed.without_target_depth);
  if (!map.groundtruth.empty()) {
    const AteOptions ate_options;  // Sim(3) alignment, eq. (14)
    try {
      const AteResult ate =
          ComputeAte(map.groundtruth, FrameTrajectory(map), ate_options);
      spdlog::info(
          "import: ATE of the poses against the ground truth: RMSE {:.4g} m "
          "({}, {} pairs)",
          ate.rmse, ToString(ate_options.alignment), ate.num_pairs);
    } catch (const std::invalid_argument& e) {
      spdlog::warn("import: no ATE against the ground truth: {}", e.what());
    }
  }
  if (loops_enabled) {
    const LoopReport& loops = imported.loops;
    spdlog::info(
        "import: loops: {} candidates considered, {} skipped as co-visible, "
        "{} beyond the bound per keyframe, {} measured, {} accepted, {} "
        "rejected ({} too few matches, {} PnP failed, {} too few inliers, {} "
        "by the alignment)",
        loops.num_candidates, loops.num_covisible, loops.num_over_per_keyframe,
        loops.num_measured, loops.num_accepted, loops.num_rejected(),
        loops.num_too_few_matches, loops.num_pnp_failed,
        loops.num_too_few_inliers, loops.num_alignment_rejected);
  }
  const ImportTimes& times = imported.times;
  spdlog::info(
      "import: times: images {:.2f} s, keyframes {:.2f} s, depth {:.2f} s, "
      "points {:.2f} s, loop features {:.2f} s, observations {:.2f} s, loops "
      "{:.2f} s, writing {:.2f} s",
      times.images, times.keyframes, times.depth, times.points,
      times.loop_features, times.observations, times.loops, write_seconds);
}

}  // namespace
}  // namespace importer
}  // namespace dpba

int main(int argc, char** argv) {
  using dpba::importer::DpbaImportOptions;
  dpba::importer::FolderSequence folders;
  std::string tum_dir;
  std::string euroc_dir;
  std::string out_dir;
  std::vector<std::string> overrides;
  DpbaImportOptions options;
  CLI::App app(
      "Writes a map directory from a calibrated image sequence: a TUM RGB-D "
      "sequence (--tum) or a EuRoC MAV mav0/ folder (--euroc) as published, "
      "or folders of <timestamp_ns> images (--images with --stereo_images or "
      "--depth_images). Keyframes chosen among the images, points with "
      "depth, observations in nearby keyframes, loop closures (ORB and "
      "PnP).",
      "dpba_import");
  CLI::Option* const tum = app.add_option(
      "--tum", tum_dir,
      "TUM RGB-D sequence folder as published (rgb.txt, depth.txt, "
      "groundtruth.txt); give the camera with --calibration");
  CLI::Option* const euroc = app.add_option(
      "--euroc", euroc_dir,
      "EuRoC MAV mav0/ folder as published (cam0/, cam1/ with data.csv, "
      "data/ and sensor.yaml, state_groundtruth_estimate0/)");
  CLI::Option* const images =
      app.add_option("--images", folders.left_images,
                     "folder of the (left) images, <timestamp_ns>.png|jpg");
  CLI::Option* const calibration = app.add_option(
      "--calibration", folders.left_calibration,
      "the (left) camera: its EuRoC sensor.yaml, or a YAML with a map.yaml "
      "camera block (any model; deploy/cameras/ has TUM's fr1, fr2, fr3)");
  CLI::Option* const stereo_images =
      app.add_option("--stereo_images", folders.right_images,
                     "with --images: folder of the right images, same "
                     "timestamps");
  CLI::Option* const stereo_calibration =
      app.add_option("--stereo_calibration", folders.right_calibration,
                     "with --images: EuRoC sensor.yaml of the right camera");
  CLI::Option* const depth_images = app.add_option(
      "--depth_images", folders.depth_images,
      "with --images, instead of the stereo pair: folder of depth images "
      "registered to the images, same timestamps, 16-bit PNG, z-depth = "
      "value / --depth_scale, 0 = none");
  CLI::Option* const depth_scale =
      app.add_option("--depth_scale", folders.depth_scale,
                     "with --depth_images: value per metre, finite and > 0 "
                     "(TUM RGB-D: 5000)");
  CLI::Option* const poses = app.add_option(
      "--poses", folders.poses,
      "TUM trajectory of the (left) camera (camera-to-world) to start from; "
      "with --tum or --euroc the ground truth when not given");
  CLI::Option* const groundtruth =
      app.add_option("--groundtruth", folders.groundtruth,
                     "with --images: TUM reference trajectory, copied into "
                     "the map (--tum and --euroc read their own)");
  app.add_option("--out", out_dir,
                 "map directory to write (replaced atomically)")
      ->required();
  app.add_option("--max_points", options.map.points.num_points,
                 "points per keyframe at most, >= 1")
      ->check(dpba::AtLeast(1))
      ->capture_default_str();
  app.add_option("--max_baseline", options.map.observations.max_baseline,
                 "m, largest distance from a point's host to a target, > 0")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--set", overrides,
                 "override an option, dotted key, e.g. keyframes.every=3 "
                 "(repeatable; keys below)");
  app.footer("\n--set keys, with their defaults:\n" +
             dpba::OptionsHelp(options) +
             "\nThe drift.* keys are for testing the pipeline against ground "
             "truth: a seeded, odometry-like drift of the starting poses, a "
             "smooth drift accumulating along the path plus small per-frame "
             "noise (no scale drift: the depth is metric). With all sigmas 0, "
             "the default, the poses are used as given.");
  tum->excludes(euroc)->excludes(images);
  euroc->excludes(images)->excludes(calibration);
  for (CLI::Option* folder_only : {stereo_images, stereo_calibration,
                                   depth_images, depth_scale, groundtruth}) {
    folder_only->needs(images);
  }
  app.callback([&] {
    if (tum->count() + euroc->count() + images->count() == 0) {
      throw CLI::ValidationError(
          "give the sequence: --tum DIR, --euroc DIR or --images DIR");
    }
    if ((tum->count() > 0 || images->count() > 0) &&
        calibration->count() == 0) {
      throw CLI::ValidationError(
          "--calibration is required with " +
          std::string(tum->count() > 0 ? "--tum" : "--images"));
    }
    if (images->count() > 0) {
      const bool stereo =
          stereo_images->count() > 0 && stereo_calibration->count() > 0 &&
          depth_images->count() == 0 && depth_scale->count() == 0;
      const bool rgbd = depth_images->count() > 0 && depth_scale->count() > 0 &&
                        stereo_images->count() == 0 &&
                        stereo_calibration->count() == 0;
      if (!stereo && !rgbd) {
        throw CLI::ValidationError(
            "give exactly one depth source with --images: --stereo_images "
            "and --stereo_calibration, or --depth_images and --depth_scale");
      }
      if (poses->count() == 0) {
        throw CLI::ValidationError("--poses is required with --images");
      }
      std::string why;
      if (rgbd && !dpba::importer::CheckDepthScale(folders.depth_scale, &why)) {
        throw CLI::ValidationError("--depth_scale", why);
      }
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
    dpba::importer::Sequence sequence;
    if (!tum_dir.empty()) {
      sequence = dpba::importer::ReadTumSequence(
          tum_dir,
          dpba::importer::ReadCalibration(folders.left_calibration).camera,
          folders.poses, options.tum, options.association);
    } else if (!euroc_dir.empty()) {
      sequence = dpba::importer::ReadEurocSequence(
          euroc_dir, folders.poses, options.euroc, options.association);
    } else {
      sequence =
          dpba::importer::ReadFolderSequence(folders, options.association);
    }
    spdlog::info(
        "import: {} images ({} without a pose skipped, {} without a depth "
        "image dropped)",
        sequence.frames.size(), sequence.num_images_without_pose,
        sequence.num_images_without_depth);
    dpba::importer::ImportedMap imported =
        dpba::importer::ReadKeyframes(sequence, options.map);
    if (options.drift.Enabled()) {
      const dpba::synth::PoseDriftOptions& drift = options.drift;
      spdlog::info(
          "import: drifting the poses: drift.rotation_sigma_deg {}, "
          "drift.translation_sigma {}, drift.frame_rotation_sigma_deg {}, "
          "drift.frame_translation_sigma {}, drift.seed {} (per keyframe)",
          drift.rotation_sigma_deg, drift.translation_sigma,
          drift.frame_rotation_sigma_deg, drift.frame_translation_sigma,
          drift.seed);
      std::vector<dpba::Frame>& frames = imported.map.frames;
      std::vector<dpba::SE3> world_from_cam;
      for (const dpba::Frame& frame : frames) {
        world_from_cam.push_back(frame.cam_from_world.Inverse());
      }
      world_from_cam = dpba::synth::DriftPoses(world_from_cam, drift);
      for (size_t i = 0; i < frames.size(); ++i) {
        frames[i].cam_from_world = world_from_cam[i].Inverse();
      }
    }
    dpba::importer::ConnectKeyframes(options.map, &imported);
    const auto write_start = std::chrono::steady_clock::now();
    dpba::WriteMap(imported.map, out_dir, &imported.images);
    dpba::importer::LogReport(imported, out_dir,
                              dpba::SecondsSince(write_start),
                              options.map.loops.enabled);
    return dpba::kExitSuccess;
  });
}
