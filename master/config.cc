#include "master/config.h"

#include <algorithm>
#include <filesystem>

#include "common/util/enum_names.h"
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/util/options.h"

namespace dpba {

std::string ToString(PointsColour colour) {
  return colour == PointsColour::kIntensity ? "intensity" : "cluster";
}

bool FromString(const std::string& name, PointsColour* colour) {
  return EnumFromName(name, {PointsColour::kIntensity, PointsColour::kCluster},
                      colour);
}

std::string ToString(Solver solver) {
  switch (solver) {
    case Solver::kPba:
      return "pba";
    case Solver::kDpba:
      return "dpba";
    default:
      return "auto";
  }
}

bool FromString(const std::string& name, Solver* solver) {
  return EnumFromName(name, {Solver::kAuto, Solver::kPba, Solver::kDpba},
                      solver);
}

bool RunConfig::Check(std::string* why) const {
  if (map.empty()) {
    *why = "'map' (the input map directory) is required";
    return false;
  }
  if (output.empty()) {
    *why = "'output' (the output directory) is required";
    return false;
  }
  if (photometric.jacobians != PhotometricJacobians::kAnalytic &&
      (pba.lm.solver != PhotometricSolver::kCeres ||
       dpba.local.lm.solver != PhotometricSolver::kCeres)) {
    *why = "'photometric.jacobians: " + ToString(photometric.jacobians) +
           "' needs the Ceres solver: set 'pba.solver' and "
           "'dpba.local.solver' to ceres";
    return false;
  }
  return true;
}

RunConfig LoadRunConfig(const std::string& path,
                        const std::vector<std::string>& overrides,
                        std::vector<std::string>* given_keys) {
  namespace fs = std::filesystem;
  if (!IsRegularFile(path)) {
    ThrowInputError(path, 0, "", "config file not found");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    ThrowInputError(path, e.mark.line + 1, "", "invalid YAML: " + e.msg);
  }
  if (!root.IsMap()) ThrowInputError(path, 1, "", "expected a YAML mapping");
  // The file may leave `map` and `output` to --set: the whole config is
  // checked once the overrides are applied.
  RunConfig config;
  LoadFields(root, path, "", &config, given_keys);
  std::vector<std::string> overridden;
  if (!overrides.empty()) {
    LoadFields(OverridesToYaml(overrides, "--set"), "--set", "", &config,
               &overridden);
  }
  CheckOptions(config, overrides.empty() ? path : path + " with --set",
               overrides.empty() ? YamlLine(root) : 0, "");
  const auto resolve = [&](const std::string& key, const std::string& value) {
    const bool from_command_line =
        std::find(overridden.begin(), overridden.end(), key) !=
        overridden.end();
    const fs::path base = from_command_line ? fs::current_path()
                                            : fs::absolute(path).parent_path();
    return (base / value).lexically_normal().string();
  };
  config.map = resolve("map", config.map);
  config.output = resolve("output", config.output);
  if (given_keys) {
    given_keys->insert(given_keys->end(), overridden.begin(), overridden.end());
  }
  return config;
}

bool UsesDpba(const RunConfig& config, int num_workers) {
  return config.solver == Solver::kDpba ||
         (config.solver == Solver::kAuto && num_workers > 0);
}

std::string RunConfigToYaml(RunConfig config) {
  return "# dpba effective configuration\n" + OptionsToYaml(config);
}

}  // namespace dpba
