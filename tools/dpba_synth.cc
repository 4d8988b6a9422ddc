// dpba_synth: writes a synthetic map directory (docs/map_format.md) with ground
// truth, rendered from a procedural room (common/synth/scene_generator.h).
//
//   dpba_synth --preset NAME [--seed N] --out DIR [--set key=value ...]
//   dpba_synth --preset NAME [--seed N] [--set key=value ...] --print-options
//
// The effective options are also written to DIR/synth.yaml.
// Exit codes: 0 success, 1 a failed run (e.g. DIR not writable), 2 bad
// command line (including an unknown or invalid --set key).
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/synth/scene_generator.h"
#include "common/util/cli.h"
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/util/logging.h"
#include "common/util/options.h"

int main(int argc, char** argv) {
  std::string preset;
  int64_t seed = dpba::synth::SceneGeneratorOptions().seed;
  std::string out_dir;
  std::vector<std::string> overrides;
  bool print_options = false;
  CLI::App app(
      "Writes a synthetic map directory with ground truth, rendered from a "
      "procedural room; the effective options also go to DIR/synth.yaml.",
      "dpba_synth");
  app.add_option("--preset", preset, "scene size and camera")
      ->required()
      ->check(CLI::IsMember(dpba::synth::PresetNames()));
  app.add_option("--seed", seed, "random seed (same seed, same bytes), >= 0")
      ->capture_default_str();
  app.add_option("--out", out_dir,
                 "map directory to write (replaced atomically); required "
                 "unless --print-options");
  app.add_option("--set", overrides,
                 "override an option, dotted key, e.g. path.num_keyframes=50 "
                 "(repeatable)");
  app.add_flag("--print-options", print_options,
               "print the effective options as YAML and exit");
  dpba::synth::SceneGeneratorOptions options;
  app.callback([&] {
    if (out_dir.empty() && !print_options) throw CLI::RequiredError("--out");
    try {
      options = dpba::synth::PresetOptions(preset);
      options.seed = seed;
      dpba::ApplyOverrides(overrides, "command line", &options);
    } catch (const dpba::InputError& e) {
      throw CLI::ValidationError(e.what());
    }
  });
  if (const auto exit_code = dpba::ParseCommandLine(&app, argc, argv)) {
    return *exit_code;
  }

  return dpba::RunProgram("dpba_synth", [&] {
    dpba::SetupLogging("synth", 0, dpba::LoggingOptions());
    const std::string yaml = dpba::OptionsToYaml(options);
    if (print_options) {
      std::cout << yaml;
      return dpba::kExitSuccess;
    }
    const dpba::synth::SyntheticMap synthetic =
        dpba::synth::GenerateSyntheticMap(options);
    dpba::synth::WriteSyntheticMap(synthetic, out_dir);
    dpba::WriteFileAtomic(out_dir + "/synth.yaml",
                          "# dpba_synth --preset " + preset + "\n" + yaml);
    const dpba::synth::SyntheticStats& stats = synthetic.stats;
    spdlog::info(
        "synth: wrote {}: {} keyframes, {} points, {} observations, {} loops "
        "({} boxes; render {:.1f} s, total {:.1f} s)",
        out_dir, synthetic.map.frames.size(), synthetic.map.points.size(),
        synthetic.map.observations.size(), synthetic.map.loops.size(),
        stats.num_boxes, stats.render_seconds, stats.total_seconds);
    spdlog::info(
        "synth: {} selected, {} dropped on depth edges, {} unobserved; of {} "
        "candidate observations {} outside, {} occluded, {} view change, {} "
        "pattern error, {} outliers",
        stats.num_selected, stats.num_depth_edge, stats.num_unobserved,
        stats.num_candidates, stats.num_outside, stats.num_occluded,
        stats.num_view_change, stats.num_pattern_error, stats.num_outliers);
    return dpba::kExitSuccess;
  });
}
