#include "common/util/yaml_file.h"

#include <algorithm>
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/util/options.h"

namespace dpba {

YAML::Node LoadYamlFile(const std::string& file) {
  if (!IsRegularFile(file)) {
    ThrowInputError(file, 0, "", "file not found");
  }
  try {
    return YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    ThrowInputError(file, e.mark.line >= 0 ? e.mark.line + 1 : 0, "", e.msg);
  }
}

YAML::Node RequiredKey(const YAML::Node& node, const std::string& key,
                       const std::string& file, const std::string& prefix) {
  const YAML::Node child = node[key];
  if (!child) {
    ThrowInputError(file, YamlLine(node), prefix + key, "missing required key");
  }
  return child;
}

void CheckMapping(const YAML::Node& node, const std::string& file,
                  const std::string& key) {
  if (!node.IsMap()) {
    ThrowInputError(file, YamlLine(node), key, "expected a mapping");
  }
}

void RejectUnknownKeys(const YAML::Node& node, const std::string& file,
                       const std::string& prefix,
                       const std::vector<std::string>& known) {
  for (const auto& entry : node) {
    const std::string key = entry.first.Scalar();
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string expected;
      for (const std::string& k : known) {
        expected += (expected.empty() ? "" : ", ") + k;
      }
      ThrowInputError(file, YamlLine(entry.first), prefix + key,
                      "unknown key (expected one of: " + expected + ")");
    }
  }
}

std::vector<double> ReadNumbers(const YAML::Node& node, const std::string& file,
                                const std::string& key, size_t count) {
  if (!node.IsSequence()) {
    ThrowInputError(file, YamlLine(node), key, "expected a list");
  }
  if (node.size() != count) {
    ThrowInputError(file, YamlLine(node), key,
                    "expected " + std::to_string(count) + " numbers, got " +
                        std::to_string(node.size()));
  }
  std::vector<double> numbers(count);
  for (size_t i = 0; i < count; ++i) {
    ReadYamlScalar(node[i], file, key + "[" + std::to_string(i) + "]",
                   &numbers[i]);
  }
  return numbers;
}

}  // namespace dpba
