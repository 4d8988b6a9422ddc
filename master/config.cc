#include "master/config.h"

#include <filesystem>

#include "common/util/error.h"
#include "common/util/options.h"

namespace dpba {

bool RunConfig::Check(std::string* why) const {
  if (map.empty()) {
    *why = "'map' (the input map directory) is required";
    return false;
  }
  if (output.empty()) {
    *why = "'output' (the output directory) is required";
    return false;
  }
  return true;
}

RunConfig LoadRunConfig(const std::string& path) {
  namespace fs = std::filesystem;
  if (!fs::is_regular_file(path)) {
    ThrowInputError(path, 0, "", "config file not found");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    ThrowInputError(path, e.mark.line + 1, "", "invalid YAML: " + e.msg);
  }
  if (!root.IsMap()) ThrowInputError(path, 1, "", "expected a YAML mapping");
  RunConfig config;
  LoadOptions(root, path, "", &config);
  const fs::path base = fs::absolute(path).parent_path();
  config.map = (base / config.map).lexically_normal().string();
  config.output = (base / config.output).lexically_normal().string();
  return config;
}

std::string RunConfigToYaml(RunConfig config) {
  return "# dpba effective configuration\n" + OptionsToYaml(config);
}

}  // namespace dpba
