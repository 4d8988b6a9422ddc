// The run's config file (MAP_FORMAT.md "The run's config"): `map:` names the
// input map, `output:` the output folder, every other key belongs to the
// options struct of one component.
#pragma once

#include <string>

#include "common/stages/augmentation.h"
#include "common/partition/clustering.h"
#include "common/map/evaluation.h"
#include "common/util/logging.h"
#include "common/stages/pba.h"
#include "common/stages/pgo.h"
#include "common/photometric/photometric_residual.h"

namespace dpba {

struct RunConfig {
  std::string map;     // input map directory (relative to the config file)
  std::string output;  // output directory (relative to the config file)
  LoggingOptions logging;
  AteOptions evaluation;
  PgoOptions pgo;
  AugmentationOptions augmentation;
  PhotometricOptions photometric;
  PbaOptions pba;
  ClusteringOptions clustering;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("map", &map, "input map directory (map format version 1)");
    v("output", &output, "output directory, created if missing");
    v("logging", &logging, "log output");
    v("evaluation", &evaluation, "trajectory evaluation against ground truth");
    v("pgo", &pgo, "Sim(3) pose-graph optimisation (sec. 3.1)");
    v("augmentation", &augmentation,
      "new observations across loop edges (sec. 3.2)");
    v("photometric", &photometric, "the photometric residual (eq. 2-3)");
    v("pba", &pba, "central Levenberg-Marquardt (sec. 3.4)");
    v("clustering", &clustering,
      "partition of the host frames for the workers (sec. 3.3, suppl. A)");
  }
  bool Check(std::string* why) const;
};

// Reads a config file; relative `map` and `output` become paths relative to
// the config file's directory. Throws InputError naming file, line and key.
RunConfig LoadRunConfig(const std::string& path);

// The effective config as YAML, every default written out.
std::string RunConfigToYaml(RunConfig config);

}  // namespace dpba
