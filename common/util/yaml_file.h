// Reading YAML files whose every error names the file, the line and the key
// (docs/design.md "Errors"), for the map's and the calibration's files.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace dpba {

// Parses `file`; throws InputError naming it when it is missing or invalid.
YAML::Node LoadYamlFile(const std::string& file);

// node[key]; throws InputError naming prefix + key when it is missing.
YAML::Node RequiredKey(const YAML::Node& node, const std::string& key,
                       const std::string& file, const std::string& prefix);

// Throws InputError naming `key` unless `node` is a mapping.
void CheckMapping(const YAML::Node& node, const std::string& file,
                  const std::string& key);

// Throws InputError naming prefix + the first key of `node` not in `known`.
void RejectUnknownKeys(const YAML::Node& node, const std::string& file,
                       const std::string& prefix,
                       const std::vector<std::string>& known);

// A list of exactly `count` finite numbers; throws InputError naming `key`
// (or key[i]) otherwise.
std::vector<double> ReadNumbers(const YAML::Node& node, const std::string& file,
                                const std::string& key, size_t count);

}  // namespace dpba
