// The run's config file (MAP_FORMAT.md "The run's config"): `map:` names the
// input map, `output:` the output folder, every other key belongs to the
// options struct of one component.
#pragma once

#include <string>

#include "common/evaluation.h"
#include "common/logging.h"

namespace dpba {

struct RunConfig {
  std::string map;     // input map directory (relative to the config file)
  std::string output;  // output directory (relative to the config file)
  LoggingOptions logging;
  AteOptions evaluation;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("map", &map, "input map directory (MAP_FORMAT.md)");
    v("output", &output, "output directory, created if missing");
    v("logging", &logging, "log output");
    v("evaluation", &evaluation, "trajectory evaluation against ground truth");
  }
  bool Check(std::string* why) const;
};

// Reads a config file; relative `map` and `output` become paths relative to
// the config file's directory. Throws InputError naming file, line and key.
RunConfig LoadRunConfig(const std::string& path);

// The effective config as YAML, every default written out.
std::string RunConfigToYaml(RunConfig config);

}  // namespace dpba
