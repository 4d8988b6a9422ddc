// The run's config file (docs/map_format.md "The run's config"): `map:`
// names the input map, `output:` the output folder, every other key belongs
// to the options struct of one component (docs/config.md lists them all).
#pragma once

#include <string>
#include <vector>

#include "common/map/evaluation.h"
#include "common/partition/clustering.h"
#include "common/photometric/photometric_residual.h"
#include "common/stages/augmentation.h"
#include "common/stages/pba.h"
#include "common/stages/pgo.h"
#include "common/util/logging.h"
#include "master/dpba.h"

namespace dpba {

// Which solver refines the map: dpba with workers and pba without (kAuto),
// or one of them.
enum class Solver { kAuto, kPba, kDpba };
// "auto" | "pba" | "dpba"; FromString is false on unknown.
std::string ToString(Solver solver);
bool FromString(const std::string& name, Solver* solver);

// The colour of each landmark in points.ply.
enum class PointsColour { kIntensity, kCluster };
// "intensity" | "cluster"; FromString is false on unknown.
std::string ToString(PointsColour colour);
bool FromString(const std::string& name, PointsColour* colour);

struct RunConfig {
  std::string map;     // input map directory (relative to the config file)
  std::string output;  // output directory (relative to the config file)
  Solver solver = Solver::kAuto;
  PointsColour points_colour = PointsColour::kIntensity;
  LoggingOptions logging;
  AteOptions evaluation;
  PgoOptions pgo;
  AugmentationOptions augmentation;
  PhotometricOptions photometric;
  PbaOptions pba;
  ClusteringOptions clustering;
  DpbaOptions dpba;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("map", &map, "input map directory (map format version 1)");
    v("output", &output, "output directory, created if missing");
    v("solver", &solver,
      "auto | pba | dpba: the central solver or the distributed one; auto: "
      "dpba with workers (mpirun -np > 1), pba without");
    v("points_colour", &points_colour,
      "intensity | cluster: colour of the landmarks in points.ply (grey "
      "level at the host pixel, or the owning cluster)");
    v("logging", &logging, "log output");
    v("evaluation", &evaluation, "trajectory evaluation against ground truth");
    v("pgo", &pgo, "Sim(3) pose-graph optimisation (sec. 3.1)");
    v("augmentation", &augmentation,
      "new observations across loop edges (sec. 3.2)");
    v("photometric", &photometric, "the photometric residual (eq. 2-3)");
    v("pba", &pba, "central Levenberg-Marquardt (sec. 3.4)");
    v("clustering", &clustering,
      "partition of the host frames for the workers (sec. 3.3, suppl. A)");
    v("dpba", &dpba, "the distributed solver (Algorithm 1, suppl. B)");
  }
  bool Check(std::string* why) const;
};

// Reads a config file, then applies the "key=value" `overrides` (the
// command line's --set) and checks the result, so the file may leave `map`
// and `output` to them. A relative `map` or `output` is relative to the
// config file's directory, or to the working directory when it comes from
// an override. `given_keys`, when not null, receives every key the file and
// the overrides set. Throws InputError naming file, line and key.
RunConfig LoadRunConfig(const std::string& path,
                        const std::vector<std::string>& overrides = {},
                        std::vector<std::string>* given_keys = nullptr);

// Whether a run with `num_workers` workers solves by dpba (config.solver).
bool UsesDpba(const RunConfig& config, int num_workers);

// The effective config as YAML, every default written out.
std::string RunConfigToYaml(RunConfig config);

}  // namespace dpba
