// The paper's Table 6 for one map: for L clusters, the average number of
// cameras (|C^l|), landmarks (∪ P_i^l) and observations (residuals of
// cluster l) per cluster as fractions of the whole map, and the average
// number of copies per camera (Σ_l |C^l| / |F|), for the balanced k-means
// and the METIS strategy, with the clustering time. The map is read without
// its images.
//
// Usage: dpba_bench_clusters --map DIR [--clusters 3,5,10,15,30]
//                            [--seed S] [--format markdown|csv]
// Exit codes: 0 success, 1 an unreadable map, 2 bad command line.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "common/map/map.h"
#include "common/map/map_io.h"
#include "common/partition/clustering.h"
#include "common/partition/decomposition.h"
#include "common/util/cli.h"

namespace dpba {
namespace {

struct BenchOptions {
  std::string map_directory;
  std::vector<int> cluster_counts = {3, 5, 10, 15, 30};
  int64_t seed = 1;
  std::string format = "markdown";
};

struct TableColumn {
  int num_clusters = 0;
  double camera_fraction = 0.0;       // mean_l |C^l| / |F|
  double landmark_fraction = 0.0;     // mean_l |points of l| / |P|
  double observation_fraction = 0.0;  // mean_l |residuals of l| / |obs|
  double copies_per_camera = 0.0;     // Σ_l |C^l| / |F|
  double single_copy_fraction = 0.0;  // frames in one scope / |F|
  int min_partition = 0;              // min_l |F^l|
  int max_partition = 0;
  bool balanced = false;
  int num_fusions = 0;
  int num_disconnected_left = 0;
  int64_t cut_residuals = 0;
  double clustering_seconds = 0.0;
  double decomposition_seconds = 0.0;
};

TableColumn Measure(const Map& map, const ProblemStructure& structure,
                    ClusteringStrategy strategy, int num_clusters,
                    int64_t seed) {
  ClusteringOptions options;
  options.strategy = strategy;
  options.num_clusters = num_clusters;
  options.seed = seed;
  const ClusteringResult clustering = ClusterFrames(map, options, 1);
  const auto start = std::chrono::steady_clock::now();
  const Decomposition decomposition =
      Decompose(structure, clustering.cluster_of_frame, num_clusters);
  TableColumn column;
  column.decomposition_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  column.num_clusters = num_clusters;
  const double num_frames = static_cast<double>(structure.num_frames);
  const double num_points = static_cast<double>(structure.point_hosts.size());
  const double num_observations =
      static_cast<double>(structure.observations.size());
  for (const ClusterScope& scope : decomposition.clusters) {
    column.camera_fraction += scope.frames.size() / num_frames;
    column.landmark_fraction += scope.points.size() / num_points;
    column.observation_fraction += scope.observations.size() / num_observations;
    column.copies_per_camera += scope.frames.size() / num_frames;
  }
  column.camera_fraction /= num_clusters;
  column.landmark_fraction /= num_clusters;
  column.observation_fraction /= num_clusters;
  column.single_copy_fraction =
      std::count(decomposition.copies_of_frame.begin(),
                 decomposition.copies_of_frame.end(), 1) /
      num_frames;
  column.min_partition = *std::min_element(clustering.cluster_sizes.begin(),
                                           clustering.cluster_sizes.end());
  column.max_partition = *std::max_element(clustering.cluster_sizes.begin(),
                                           clustering.cluster_sizes.end());
  column.balanced = clustering.balanced;
  column.num_fusions = static_cast<int>(clustering.fusions.size());
  column.num_disconnected_left = clustering.num_disconnected_left;
  column.cut_residuals = clustering.cut_residuals;
  column.clustering_seconds = clustering.seconds;
  return column;
}

std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, value);
  return buffer;
}

void PrintMarkdown(ClusteringStrategy strategy,
                   const std::vector<TableColumn>& columns) {
  std::cout << "\n### " << ToString(strategy) << "\n\n| # clusters | pba |";
  for (const TableColumn& c : columns) {
    std::cout << " " << c.num_clusters << " |";
  }
  std::cout << "\n|---|---|";
  for (size_t k = 0; k < columns.size(); ++k) std::cout << "---|";
  std::cout << "\n";
  const auto row = [&columns](const std::string& name, const std::string& pba,
                              auto cell) {
    std::cout << "| " << name << " | " << pba << " |";
    for (const TableColumn& c : columns) std::cout << " " << cell(c) << " |";
    std::cout << "\n";
  };
  row("no-overlap ratio", "1.00",
      [](const TableColumn& c) { return Fixed(1.0 / c.num_clusters, 2); });
  row("# cam / cluster", "1.00",
      [](const TableColumn& c) { return Fixed(c.camera_fraction, 2); });
  row("# lm / cluster", "1.00",
      [](const TableColumn& c) { return Fixed(c.landmark_fraction, 2); });
  row("# obs / cluster", "1.00",
      [](const TableColumn& c) { return Fixed(c.observation_fraction, 2); });
  row("copies / camera", "1.00",
      [](const TableColumn& c) { return Fixed(c.copies_per_camera, 2); });
  row("single-copy cameras", "1.00",
      [](const TableColumn& c) { return Fixed(c.single_copy_fraction, 2); });
  row("\\|F^l\\| min-max", "-", [](const TableColumn& c) {
    return std::to_string(c.min_partition) + "-" +
           std::to_string(c.max_partition);
  });
  row("balanced", "-",
      [](const TableColumn& c) { return c.balanced ? "yes" : "no"; });
  row("fusions / disconnected left", "-", [](const TableColumn& c) {
    return std::to_string(c.num_fusions) + " / " +
           std::to_string(c.num_disconnected_left);
  });
  row("cut residuals", "0",
      [](const TableColumn& c) { return std::to_string(c.cut_residuals); });
  row("clustering time [s]", "-",
      [](const TableColumn& c) { return Fixed(c.clustering_seconds, 3); });
  row("decomposition time [s]", "-",
      [](const TableColumn& c) { return Fixed(c.decomposition_seconds, 3); });
}

void PrintCsvRow(ClusteringStrategy strategy, const TableColumn& c) {
  std::cout << ToString(strategy) << "," << c.num_clusters << ","
            << Fixed(c.camera_fraction, 4) << ","
            << Fixed(c.landmark_fraction, 4) << ","
            << Fixed(c.observation_fraction, 4) << ","
            << Fixed(c.copies_per_camera, 4) << ","
            << Fixed(c.single_copy_fraction, 4) << "," << c.min_partition << ","
            << c.max_partition << "," << (c.balanced ? 1 : 0) << ","
            << c.num_fusions << "," << c.num_disconnected_left << ","
            << c.cut_residuals << "," << Fixed(c.clustering_seconds, 4) << ","
            << Fixed(c.decomposition_seconds, 4) << "\n";
}

int Run(const BenchOptions& options) {
  MapReadOptions read_options;
  read_options.check_images = false;
  const Map map = ReadMap(options.map_directory, read_options);
  const ProblemStructure structure =
      MakeProblemStructure(ObservationGraph(map));
  const int num_frames = static_cast<int>(structure.num_frames);
  if (options.format == "markdown") {
    std::cout << "map " << options.map_directory << ": " << num_frames
              << " frames, " << structure.point_hosts.size() << " landmarks, "
              << structure.observations.size() << " observations\n";
  } else {
    std::cout << "strategy,clusters,cam_fraction,lm_fraction,obs_fraction,"
                 "copies_per_camera,single_copy_fraction,min_partition,"
                 "max_partition,balanced,fusions,disconnected_left,"
                 "cut_residuals,clustering_seconds,decomposition_seconds\n";
  }
  for (ClusteringStrategy strategy :
       {ClusteringStrategy::kKMeans, ClusteringStrategy::kMetis}) {
    std::vector<TableColumn> columns;
    for (int num_clusters : options.cluster_counts) {
      if (num_clusters > num_frames) continue;
      columns.push_back(
          Measure(map, structure, strategy, num_clusters, options.seed));
      if (options.format == "csv") PrintCsvRow(strategy, columns.back());
    }
    if (options.format == "markdown") PrintMarkdown(strategy, columns);
  }
  return 0;
}

int Main(int argc, char** argv) {
  BenchOptions options;
  CLI::App app(
      "The paper's Table 6 for one map: cameras, landmarks and observations "
      "per cluster as fractions of the map, and copies per camera, for "
      "k-means and METIS clusterings.",
      "dpba_bench_clusters");
  app.add_option("--map", options.map_directory,
                 "map directory (its images are not read)")
      ->required();
  app.add_option("--clusters", options.cluster_counts,
                 "comma-separated cluster counts L, each >= 1 (those above "
                 "the number of frames are skipped)")
      ->capture_default_str()
      ->delimiter(',')
      ->check(AtLeast(1));
  app.add_option("--seed", options.seed, "seed of the clusterings")
      ->capture_default_str();
  app.add_option("--format", options.format, "output table format")
      ->capture_default_str()
      ->check(CLI::IsMember({"markdown", "csv"}));
  if (const auto exit_code = ParseCommandLine(&app, argc, argv)) {
    return *exit_code;
  }
  return RunProgram("dpba_bench_clusters", [&] { return Run(options); });
}

}  // namespace
}  // namespace dpba

int main(int argc, char** argv) { return dpba::Main(argc, argv); }
