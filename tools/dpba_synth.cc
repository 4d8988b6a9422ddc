// dpba_synth: writes a synthetic map directory (MAP_FORMAT.md) with ground
// truth, rendered from a procedural room (tools/synth/scene_generator.h).
//
//   dpba_synth --preset NAME [--seed N] --out DIR [--set key=value ...]
//   dpba_synth --preset NAME [--seed N] [--set key=value ...] --print-options
//
// The effective options are also written to DIR/synth.yaml.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/util/logging.h"
#include "common/util/options.h"
#include "tools/synth/scene_generator.h"

namespace {

constexpr int kExitUsage = 2;

void PrintUsage(std::ostream& out) {
  std::string presets;
  for (const std::string& name : dpba::synth::PresetNames()) {
    presets += (presets.empty() ? "" : " | ") + name;
  }
  out << "usage: dpba_synth --preset NAME [--seed N] --out DIR "
         "[--set key=value ...] [--print-options]\n"
         "  --preset NAME     " << presets << "\n"
         "  --seed N          random seed (same seed, same bytes), >= 0\n"
         "  --out DIR         map directory to write (replaced atomically)\n"
         "  --set key=value   override an option, dotted keys, e.g. "
         "path.num_keyframes=50\n"
         "  --print-options   print the effective options as YAML and exit\n";
}

int UsageError(const std::string& message) {
  std::cerr << "dpba_synth: " << message << "\n";
  PrintUsage(std::cerr);
  return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  std::string preset;
  std::string out_dir;
  std::vector<std::string> overrides;
  bool print_options = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&](std::string* target) {
      if (i + 1 >= argc) return false;
      *target = argv[++i];
      return true;
    };
    std::string text;
    if (arg == "--help" || arg == "-h") {
      PrintUsage(std::cout);
      return 0;
    } else if (arg == "--preset") {
      if (!value(&preset)) return UsageError("--preset needs a name");
    } else if (arg == "--out") {
      if (!value(&out_dir)) return UsageError("--out needs a directory");
    } else if (arg == "--seed") {
      if (!value(&text)) return UsageError("--seed needs a number");
      overrides.push_back("seed=" + text);
    } else if (arg == "--set") {
      if (!value(&text)) return UsageError("--set needs key=value");
      overrides.push_back(text);
    } else if (arg == "--print-options") {
      print_options = true;
    } else {
      return UsageError("unknown argument '" + arg + "'");
    }
  }
  if (preset.empty()) return UsageError("--preset is required");
  if (out_dir.empty() && !print_options) return UsageError("--out is required");

  try {
    dpba::SetupLogging("synth", 0, dpba::LoggingOptions());
    dpba::synth::SceneGeneratorOptions options =
        dpba::synth::PresetOptions(preset);
    dpba::ApplyOverrides(overrides, "command line", &options);
    const std::string yaml = dpba::OptionsToYaml(options);
    if (print_options) {
      std::cout << yaml;
      return 0;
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
  } catch (const dpba::InputError& e) {
    std::cerr << "dpba_synth: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "dpba_synth: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
