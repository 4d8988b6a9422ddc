// The master's outer loop (RunDpba) with 1-4 workers in one process, over
// the in-process transport: the result does not depend on how the clusters
// are dealt, and every fault a worker can report, a reply that does not fit
// the setup, a reply that does not decode, a worker that ends and an image
// that vanished end the run with an error naming the worker, the cluster or
// the file, with no thread left waiting (docs/design.md "Faults"). What only
// mpirun shows, a killed rank, stays in dpba_faults_test.sh.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/map/map.h"
#include "common/map/map_io.h"
#include "common/map/observation_graph.h"
#include "common/partition/clustering.h"
#include "common/partition/decomposition.h"
#include "common/photometric/map_problem.h"
#include "common/photometric/photometric_problem.h"
#include "common/stages/pba.h"
#include "common/synth/scene_generator.h"
#include "common/util/error.h"
#include "common/util/signals.h"
#include "master/checkpoint.h"
#include "master/dpba.h"
#include "master/master.h"
#include "tests/support/in_process_comm.h"
#include "tests/support/temp_dir.h"
#include "tests/support/tiny_scene.h"
#include "worker/worker.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;
using proto::Tag;
using test_support::InProcessAbort;
using test_support::InProcessNetwork;

constexpr int kNumClusters = 4;
constexpr int kOuterIterations = 4;

// The tiny scene written once for every test of the binary.
class DpbaLoopTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test_support::ScopedTempDir("dpba_loop_test");
    synth::WriteSyntheticMap(
        synth::GenerateSyntheticMap(test_support::TinySceneOptions(3)),
        dir_->File("map"));
  }
  static void TearDownTestSuite() { delete dir_; }

  // The map as read, and its decomposition into kNumClusters clusters.
  static Map ReadTinyMap() { return ReadMap(dir_->File("map")); }
  // With max_copies_per_camera > 0 the scopes are cut to that bound.
  static Decomposition DecomposeTinyMap(
      const Map& map, double max_copies_per_camera = 0.0,
      ResidualAssignment residuals = ResidualAssignment::kShared) {
    ClusteringOptions clustering;
    clustering.num_clusters = kNumClusters;
    const ClusteringResult result = ClusterFrames(map, clustering, 0);
    return Decompose(MakeProblemStructure(ObservationGraph(map)),
                     result.cluster_of_frame, result.num_clusters,
                     max_copies_per_camera, residuals);
  }
  static DpbaOptions Options() {
    DpbaOptions options;
    options.max_outer_iterations = kOuterIterations;
    options.function_tolerance = 0.0;
    return options;
  }

  static test_support::ScopedTempDir* dir_;
};
test_support::ScopedTempDir* DpbaLoopTest::dir_ = nullptr;

// RunWorker on ranks 1..size-1 of `network`, each in its own thread, until
// Join; a rank's thread closes it when it returns or throws.
class WorkerThreads {
 public:
  // `serve` replaces RunWorker on the ranks it returns true for.
  using Serve = std::function<bool(proto::Communicator& comm)>;
  explicit WorkerThreads(InProcessNetwork* network, const Serve& serve = {})
      : network_(network), exit_codes_(network->size(), -1) {
    for (int r = 1; r < network->size(); ++r) {
      threads_.emplace_back([this, r, serve] {
        proto::Communicator& comm = network_->rank(r);
        try {
          exit_codes_[r] = serve && serve(comm) ? 1 : RunWorker(comm);
        } catch (const InProcessAbort& abort) {
          exit_codes_[r] = abort.code;
        }
        network_->Close(r);
      });
    }
  }
  ~WorkerThreads() { Join(); }

  // Sends every worker `command` (as the master's control loop does after
  // a run), then waits for the threads: none may be left waiting.
  void Stop(proto::Command command) {
    proto::Communicator& master = network_->rank(0);
    proto::ControlMessage control;
    control.command = command;
    for (int r = 1; r < network_->size(); ++r) {
      master.Send(control, r, Tag::kControl);
      if (command == proto::Command::kFinish) {
        const auto report =
            master.Recv<proto::WorkerReport>(r, Tag::kWorkerReport);
        EXPECT_EQ(report.error, "") << "worker " << r;
      }
    }
    Join();
  }
  void Join() {
    for (std::thread& thread : threads_) {
      if (thread.joinable()) thread.join();
    }
  }
  int exit_code(int r) const { return exit_codes_.at(r); }

 private:
  InProcessNetwork* network_;
  std::vector<int> exit_codes_;
  std::vector<std::thread> threads_;
};

// Rewrites the messages of type Message under `tag` that rank `source`
// sends to `destination` (every one when destination < 0) with `change`.
template <class Message>
void FilterMessages(InProcessNetwork* network, int source, int destination,
                    Tag tag, std::function<void(Message*)> change) {
  network->SetSendFilter(source, [=](int to, Tag sent_tag, std::string* bytes) {
    if (sent_tag != tag || (destination >= 0 && to != destination)) return;
    Message message = proto::Deserialize<Message>(*bytes);
    change(&message);
    *bytes = proto::Serialize(message);
  });
}

// RunDpba on rank 0 of `network`, its workers started by the caller; the
// error it throws, "" when none. The map keeps the result.
std::string RunDpbaOn(InProcessNetwork* network, const DpbaOptions& options,
                      Decomposition decomposition, Map* map,
                      DpbaResult* result = nullptr,
                      const PhotometricOptions& photometric = {}) {
  try {
    DpbaResult run =
        RunDpba(options, photometric, MakeMapProblemData(*map),
                std::move(decomposition), 1, map, network->rank(0));
    if (result) *result = std::move(run);
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

// RunDpbaOn `decomposition` with 2 workers: it ends without an error, below
// 0.9x its initial global cost.
void ExpectTheCostToFall(const DpbaOptions& options,
                         Decomposition decomposition, Map* map) {
  InProcessNetwork network(3);
  WorkerThreads workers(&network);
  DpbaResult result;
  ASSERT_EQ(
      RunDpbaOn(&network, options, std::move(decomposition), map, &result), "");
  workers.Stop(proto::Command::kFinish);
  EXPECT_LT(result.final_global_cost, 0.9 * result.initial_global_cost);
}

TEST_F(DpbaLoopTest, ResultDoesNotDependOnTheNumberOfWorkers) {
  std::vector<Map> results;
  for (int num_workers : {1, 2, 4}) {
    SCOPED_TRACE(std::to_string(num_workers) + " workers");
    Map map = ReadTinyMap();
    InProcessNetwork network(1 + num_workers);
    WorkerThreads workers(&network);
    DpbaResult result;
    ASSERT_EQ(
        RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map, &result),
        "");
    workers.Stop(proto::Command::kFinish);
    for (int r = 1; r <= num_workers; ++r) EXPECT_EQ(workers.exit_code(r), 0);
    EXPECT_EQ(result.num_clusters, kNumClusters);
    ASSERT_EQ(result.iterations.size(), static_cast<size_t>(kOuterIterations));
    EXPECT_LT(result.final_global_cost, 0.9 * result.initial_global_cost);
    for (const DpbaIterationRecord& record : result.iterations) {
      EXPECT_EQ(record.clusters_without_step, 0) << record.iteration;
    }
    EXPECT_GT(network.rank(0).bytes_sent(), 0);
    results.push_back(std::move(map));
  }
  // Each cluster's local update is the same wherever it runs, and the
  // consensus takes the clusters in one order.
  for (size_t n = 1; n < results.size(); ++n) {
    for (size_t i = 0; i < results[0].frames.size(); ++i) {
      const Frame& a = results[0].frames[i];
      const Frame& b = results[n].frames[i];
      EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation)
          << "frame " << i;
      EXPECT_EQ(a.cam_from_world.rotation.coeffs(),
                b.cam_from_world.rotation.coeffs())
          << "frame " << i;
      EXPECT_EQ(a.a, b.a);
      EXPECT_EQ(a.b, b.b);
    }
    for (size_t q = 0; q < results[0].points.size(); ++q) {
      EXPECT_EQ(results[0].points[q].inv_dist_host,
                results[n].points[q].inv_dist_host)
          << "point " << q;
    }
  }
}

// With a spill path the map's points and observations wait in a file during
// the outer loop (the map handed to on_iteration has none, but for the last
// record, completed at the finish) and come back for the finish: the result
// is the one kept in memory, and the file is gone.
TEST_F(DpbaLoopTest, SpillingThePointsAndObservationsChangesNothing) {
  Map kept = ReadTinyMap();
  {
    InProcessNetwork network(3);
    WorkerThreads workers(&network);
    ASSERT_EQ(RunDpbaOn(&network, Options(), DecomposeTinyMap(kept), &kept),
              "");
    workers.Stop(proto::Command::kFinish);
  }
  const test_support::ScopedTempDir spill_dir("dpba_loop_test_spill");
  Map spilled_map = ReadTinyMap();
  Decomposition decomposition = DecomposeTinyMap(spilled_map);
  PhotometricProblemData data = MakeMapProblemData(spilled_map);
  SpilledMapStructure spilled(&spilled_map, spill_dir.File("structure"));
  InProcessNetwork network(3);
  WorkerThreads workers(&network);
  int iterations_without_points = 0;
  RunDpba(
      Options(), PhotometricOptions{}, std::move(data),
      std::move(decomposition), 1, &spilled_map, network.rank(0),
      [&](DpbaIterationRecord*, const Map& current) {
        iterations_without_points +=
            current.points.empty() && current.observations.empty();
      },
      nullptr, {}, &spilled);
  workers.Stop(proto::Command::kFinish);
  EXPECT_EQ(iterations_without_points, kOuterIterations - 1);
  EXPECT_TRUE(fs::is_empty(spill_dir.path()));
  ASSERT_EQ(spilled_map.points.size(), kept.points.size());
  ASSERT_EQ(spilled_map.observations.size(), kept.observations.size());
  for (size_t q = 0; q < kept.points.size(); ++q) {
    EXPECT_EQ(spilled_map.points[q].id, kept.points[q].id);
    EXPECT_EQ(spilled_map.points[q].inv_dist_host, kept.points[q].inv_dist_host)
        << "point " << q;
  }
  for (size_t i = 0; i < kept.frames.size(); ++i) {
    EXPECT_EQ(spilled_map.frames[i].cam_from_world.translation,
              kept.frames[i].cam_from_world.translation)
        << "frame " << i;
  }
  EXPECT_EQ(spilled_map.PointIndex(kept.points[0].id), 0);
}

// Under the copies bound some residuals are in no cluster and the scopes are
// smaller; the loop runs on them as on any decomposition and still lowers
// its global cost (the cost of the residuals the owners hold).
TEST_F(DpbaLoopTest, RunsOnADecompositionUnderTheCopiesBound) {
  Map map = ReadTinyMap();
  const Decomposition unbounded = DecomposeTinyMap(map);
  Decomposition bounded = DecomposeTinyMap(map, 1.1);
  int64_t unbounded_copies = 0, bounded_copies = 0;
  for (int l = 0; l < kNumClusters; ++l) {
    unbounded_copies += unbounded.clusters[l].frames.size();
    bounded_copies += bounded.clusters[l].frames.size();
  }
  ASSERT_LT(bounded_copies, unbounded_copies);
  EXPECT_LE(bounded_copies, 1.1 * map.frames.size());
  EXPECT_GT(bounded.num_dropped_observations, 0);
  ExpectTheCostToFall(Options(), std::move(bounded), &map);
}

// With each residual only in its point's owner (clustering.residuals:
// owner) a cluster holds only its own points, fewer residuals than with
// shared ones; the run works as well and most points come back refined.
TEST_F(DpbaLoopTest, RunsWithEachResidualOnlyInItsOwner) {
  Map map = ReadTinyMap();
  const Map start = map;
  Decomposition owner = DecomposeTinyMap(map, 0.0, ResidualAssignment::kOwner);
  const Decomposition shared = DecomposeTinyMap(map);
  size_t owner_residuals = 0, shared_residuals = 0;
  for (int l = 0; l < kNumClusters; ++l) {
    owner_residuals += owner.clusters[l].observations.size();
    shared_residuals += shared.clusters[l].observations.size();
  }
  ASSERT_LT(owner_residuals, shared_residuals);
  ExpectTheCostToFall(Options(), std::move(owner), &map);
  size_t moved = 0;
  for (size_t q = 0; q < map.points.size(); ++q) {
    moved += map.points[q].inv_dist_host != start.points[q].inv_dist_host;
  }
  EXPECT_GT(moved, map.points.size() / 2);
}

// The workers read their images as the run's photometric options say: the
// global cost they report at the start is eq. (1) evaluated centrally with
// the same interpolation, which differs from DSO's.
TEST_F(DpbaLoopTest, WorkersReadTheImagesAsThePhotometricOptionsSay) {
  Map map = ReadTinyMap();
  const std::vector<Image> images = LoadFrameImages(map);
  const auto central_cost = [&](ImageInterpolation interpolation) {
    PhotometricOptions photometric;
    photometric.interpolation = interpolation;
    const PhotometricProblem problem(MakeCentralProblemData(map, images),
                                     ImagePointers(images), photometric,
                                     PbaOptions().lm.min_inv_dist);
    return problem.EvaluateCost().photometric;
  };
  const double dso = central_cost(ImageInterpolation::kDso);
  const double bicubic = central_cost(ImageInterpolation::kBicubic);
  ASSERT_GT(std::abs(bicubic - dso), 1e-3 * dso);

  PhotometricOptions photometric;
  photometric.interpolation = ImageInterpolation::kBicubic;
  InProcessNetwork network(3);
  WorkerThreads workers(&network);
  DpbaOptions options = Options();
  options.max_outer_iterations = 1;
  DpbaResult result;
  ASSERT_EQ(RunDpbaOn(&network, options, DecomposeTinyMap(map), &map, &result,
                      photometric),
            "");
  workers.Stop(proto::Command::kFinish);
  EXPECT_NEAR(result.initial_global_cost, bicubic, 1e-9 * bicubic);
}

// A run resumed from a checkpoint, on another number of workers, ends where
// the uninterrupted run ends (docs/design.md "Checkpoints"), with the same
// records; the checkpoint goes through its file.
TEST_F(DpbaLoopTest, ResumedRunEqualsTheUninterruptedOne) {
  DpbaOptions options = Options();
  options.max_outer_iterations = 7;
  options.checkpoint_every = 3;
  const test_support::ScopedTempDir out("dpba_loop_test_checkpoint");
  const std::string path = out.File(kCheckpointFile);
  std::vector<int> checkpoints;
  Map uninterrupted = ReadTinyMap();
  DpbaResult expected;
  {
    InProcessNetwork network(3);
    WorkerThreads workers(&network);
    expected = RunDpba(
        options, PhotometricOptions{}, MakeMapProblemData(uninterrupted),
        DecomposeTinyMap(uninterrupted), 1, &uninterrupted, network.rank(0), {},
        nullptr, [&](const DpbaCheckpoint& checkpoint) {
          checkpoints.push_back(checkpoint.next_iteration);
          if (checkpoint.next_iteration == 3) {
            WriteCheckpoint(path, "config", checkpoint);
          }
        });
    workers.Stop(proto::Command::kFinish);
  }
  EXPECT_EQ(checkpoints, (std::vector<int>{3, 6}));
  std::string config;
  const DpbaCheckpoint checkpoint = ReadCheckpoint(path, &config);
  EXPECT_EQ(config, "config");
  Map resumed = ReadTinyMap();
  InProcessNetwork network(5);
  WorkerThreads workers(&network);
  std::vector<int> replayed;
  const DpbaResult result = RunDpba(
      options, PhotometricOptions{}, MakeMapProblemData(resumed),
      DecomposeTinyMap(resumed), 1, &resumed, network.rank(0),
      [&](DpbaIterationRecord* record, const Map&) {
        replayed.push_back(record->iteration);
      },
      &checkpoint);
  workers.Stop(proto::Command::kFinish);
  EXPECT_EQ(replayed, (std::vector<int>{1, 2, 3, 4, 5, 6, 7}));
  ASSERT_EQ(result.iterations.size(), expected.iterations.size());
  for (size_t n = 0; n < result.iterations.size(); ++n) {
    EXPECT_EQ(result.iterations[n].global_cost,
              expected.iterations[n].global_cost)
        << n;
  }
  EXPECT_EQ(result.final_global_cost, expected.final_global_cost);
  for (size_t i = 0; i < resumed.frames.size(); ++i) {
    EXPECT_EQ(resumed.frames[i].cam_from_world.translation,
              uninterrupted.frames[i].cam_from_world.translation)
        << "frame " << i;
    EXPECT_EQ(resumed.frames[i].a, uninterrupted.frames[i].a);
  }
  for (size_t q = 0; q < resumed.points.size(); ++q) {
    EXPECT_EQ(resumed.points[q].inv_dist_host,
              uninterrupted.points[q].inv_dist_host)
        << "point " << q;
  }
}

// --resume names the first config key that differs from the checkpoint's.
TEST(ConfigDifference, NamesTheFirstKeyThatDiffers) {
  EXPECT_EQ(ConfigDifference("a: 1\nb:\n  c: x\n", "b:\n  c: x\na: 1\n"), "");
  EXPECT_EQ(ConfigDifference("a: 1\nb:\n  c: x\n  d: [1, 2]\n",
                             "a: 1\nb:\n  c: y\n  d: [1, 3]\n"),
            "b.c: x in the checkpoint, y now");
  EXPECT_EQ(ConfigDifference("b:\n  d: [1, 2]\n", "b:\n  d: [1, 3]\n"),
            "b.d[1]: 2 in the checkpoint, 3 now");
  EXPECT_EQ(ConfigDifference("a: 1\n", "a: 1\nz: 2\n"),
            "z: (unset) in the checkpoint, 2 now");
}

// A file that is not a checkpoint, or a truncated one, is an InputError
// naming it.
TEST(ReadCheckpoint, RejectsWhatIsNotACheckpointNamingTheFile) {
  const test_support::ScopedTempDir dir("dpba_checkpoint_test");
  std::string config;
  const std::string other = dir.File("other.bin");
  std::ofstream(other) << "not a checkpoint";
  try {
    ReadCheckpoint(other, &config);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(other + ": not a dpba checkpoint"),
              std::string::npos)
        << e.what();
  }
  DpbaCheckpoint checkpoint;
  checkpoint.state.resize(3);
  const std::string truncated = dir.File("truncated.bin");
  WriteCheckpoint(truncated, "a: 1\n", checkpoint);
  fs::resize_file(truncated, fs::file_size(truncated) - 5);
  try {
    ReadCheckpoint(truncated, &config);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the checkpoint does not decode"),
              std::string::npos)
        << e.what();
  }
}

// SIGUSR1 (RequestCheckpoint here) makes dpba checkpoint at the end of the
// current outer iteration and stop, the workers back in their control loop;
// the resumed run ends as the uninterrupted one.
TEST_F(DpbaLoopTest, SignalledRunCheckpointsStopsAndResumes) {
  DpbaOptions options = Options();
  options.checkpoint_every = 0;
  Map uninterrupted = ReadTinyMap();
  {
    InProcessNetwork network(3);
    WorkerThreads workers(&network);
    ASSERT_EQ(RunDpbaOn(&network, options, DecomposeTinyMap(uninterrupted),
                        &uninterrupted),
              "");
    workers.Stop(proto::Command::kFinish);
  }
  Map map = ReadTinyMap();
  std::vector<DpbaCheckpoint> checkpoints;
  {
    InProcessNetwork network(3);
    WorkerThreads workers(&network);
    RequestCheckpoint();
    EXPECT_THROW(
        RunDpba(options, PhotometricOptions{}, MakeMapProblemData(map),
                DecomposeTinyMap(map), 1, &map, network.rank(0), {}, nullptr,
                [&](const DpbaCheckpoint& checkpoint) {
                  checkpoints.push_back(checkpoint);
                }),
        DpbaStopped);
    EXPECT_FALSE(network.rank(0).in_exchange());
    workers.Stop(proto::Command::kFinish);
    EXPECT_EQ(workers.exit_code(1), 0);
  }
  ASSERT_EQ(checkpoints.size(), 1u);
  EXPECT_EQ(checkpoints[0].next_iteration, 1);
  EXPECT_FALSE(TakeCheckpointRequest());
  Map resumed = ReadTinyMap();
  InProcessNetwork network(2);
  WorkerThreads workers(&network);
  RunDpba(options, PhotometricOptions{}, MakeMapProblemData(resumed),
          DecomposeTinyMap(resumed), 1, &resumed, network.rank(0), {},
          &checkpoints[0]);
  workers.Stop(proto::Command::kFinish);
  for (size_t i = 0; i < resumed.frames.size(); ++i) {
    EXPECT_EQ(resumed.frames[i].cam_from_world.translation,
              uninterrupted.frames[i].cam_from_world.translation)
        << "frame " << i;
  }
}

// A checkpoint of other clusters is refused before the workers are busy.
TEST_F(DpbaLoopTest, CheckpointOfOtherClustersIsRefused) {
  DpbaCheckpoint checkpoint;
  checkpoint.clusters.resize(kNumClusters + 1);
  Map map = ReadTinyMap();
  InProcessNetwork network(3);
  WorkerThreads workers(&network);
  std::string error;
  try {
    RunDpba(Options(), PhotometricOptions{}, MakeMapProblemData(map),
            DecomposeTinyMap(map), 1, &map, network.rank(0), {}, &checkpoint);
  } catch (const std::exception& e) {
    error = e.what();
  }
  EXPECT_EQ(error.rfind("dpba: cannot resume: the checkpoint has 5 clusters, "
                        "this run 4",
                        0),
            0u)
      << error;
  EXPECT_FALSE(network.rank(0).in_exchange());
  workers.Stop(proto::Command::kAbort);
}

// A worker's error in a local update (here: a command for a cluster it does
// not hold, in the third outer iteration) comes back in its reply; the
// master stops every worker and names the worker.
TEST_F(DpbaLoopTest, WorkerErrorInALocalUpdateNamesTheWorker) {
  Map map = ReadTinyMap();
  InProcessNetwork network(3);
  int commands = 0;
  FilterMessages<proto::IterationCommand>(
      &network, 0, 2, Tag::kIterationCommand,
      [&](proto::IterationCommand* command) {
        if (++commands == 3) command->clusters[0].cluster = 99;
      });
  WorkerThreads workers(&network);
  EXPECT_EQ(RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map),
            "worker 2: cluster 99 is not held by this worker");
  EXPECT_FALSE(network.rank(0).in_exchange());
  workers.Stop(proto::Command::kAbort);
  EXPECT_EQ(workers.exit_code(1), 1);
  EXPECT_EQ(workers.exit_code(2), 1);
}

// An observation chunk that is not the one due (one that starts after the
// first observation, or whose scope entries are short of its observations)
// or a setup that announces an observation count its scope cannot have (a
// negative one, more than its points times its frames) is a CommError on
// the worker, which ends the job as one in any message does (it logs the
// message, the cluster and the observations due).
TEST_F(DpbaLoopTest, ObservationsNotAsDueEndTheJob) {
  using Corrupt = std::function<void(InProcessNetwork*)>;
  const auto chunk = [](std::function<void(proto::ObservationChunk*)> edit) {
    return Corrupt([edit](InProcessNetwork* network) {
      FilterMessages<proto::ObservationChunk>(network, 0, 1,
                                              Tag::kObservationChunk, edit);
    });
  };
  const auto setup_count = [](int64_t count) {
    return Corrupt([count](InProcessNetwork* network) {
      FilterMessages<proto::ClusterSetup>(network, 0, 2, Tag::kClusterSetup,
                                          [count](proto::ClusterSetup* setup) {
                                            setup->num_observations = count;
                                          });
    });
  };
  const std::vector<Corrupt> corruptions = {
      chunk([](proto::ObservationChunk* c) { c->first += 1; }),
      chunk([](proto::ObservationChunk* c) { c->weights.pop_back(); }),
      chunk([](proto::ObservationChunk* c) { c->indices.clear(); }),
      setup_count(-1), setup_count(int64_t{1} << 40)};
  for (size_t n = 0; n < corruptions.size(); ++n) {
    SCOPED_TRACE("corruption " + std::to_string(n));
    Map map = ReadTinyMap();
    InProcessNetwork network(3);
    corruptions[n](&network);
    WorkerThreads workers(&network);
    EXPECT_EQ(RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map),
              "the job was aborted with code 1");
    workers.Join();
    for (int r = 1; r <= 2; ++r) EXPECT_EQ(workers.exit_code(r), 1) << r;
  }
}

// An image that does not decode fails the worker's setup; the error comes
// with its first reply and names the worker, the cluster and the image.
TEST_F(DpbaLoopTest, ImageThatDoesNotDecodeNamesWorkerClusterAndImage) {
  Map map = ReadTinyMap();
  const Decomposition decomposition = DecomposeTinyMap(map);
  InProcessNetwork network(3);
  std::string image;
  FilterMessages<proto::ImageFile>(
      &network, 0, 1, Tag::kImageFile, [&](proto::ImageFile* file) {
        if (!image.empty()) return;
        file->bytes = "not an image";
        const ClusterScope& scope = decomposition.clusters[file->cluster];
        image = map.frames[scope.frames[file->frame]].image;
      });
  WorkerThreads workers(&network);
  const std::string error =
      RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map);
  ASSERT_FALSE(image.empty());
  // Worker 1 holds clusters 0 and 2.
  EXPECT_EQ(
      error.rfind("worker 1: building the local problem of cluster 0: ", 0), 0u)
      << error;
  EXPECT_NE(error.find(image + ": cannot decode the image"), std::string::npos)
      << error;
  workers.Stop(proto::Command::kAbort);
}

// A reply without one of the worker's clusters does not fit the setup.
TEST_F(DpbaLoopTest, ReplyWithoutOneOfItsClustersNamesWorkerAndCluster) {
  Map map = ReadTinyMap();
  InProcessNetwork network(3);
  FilterMessages<proto::IterationReply>(
      &network, 1, 0, Tag::kIterationReply,
      [](proto::IterationReply* reply) { reply->clusters.pop_back(); });
  WorkerThreads workers(&network);
  EXPECT_EQ(RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map),
            "worker 1: cluster 2 is missing from the reply");
  workers.Stop(proto::Command::kAbort);
}

// A NaN from a local update fails the run naming the worker, the cluster
// and the frame; it never reaches the map.
TEST_F(DpbaLoopTest, NanFromALocalUpdateNamesWorkerClusterAndFrame) {
  Map map = ReadTinyMap();
  const Decomposition decomposition = DecomposeTinyMap(map);
  int64_t frame = -1;
  for (size_t k = 0; k < decomposition.clusters[1].frames.size(); ++k) {
    if (decomposition.clusters[1].frame_is_shared[k]) {
      frame = decomposition.clusters[1].frames[k];
      break;
    }
  }
  ASSERT_GE(frame, 0);
  InProcessNetwork network(3);
  int replies = 0;
  FilterMessages<proto::IterationReply>(
      &network, 2, 0, Tag::kIterationReply, [&](proto::IterationReply* reply) {
        if (++replies == 2) reply->clusters[0].consensus_frames[0][4] = NAN;
      });
  WorkerThreads workers(&network);
  EXPECT_EQ(RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map),
            "worker 2: cluster 1: frame " + std::to_string(frame) +
                " is not finite after the local update");
  workers.Stop(proto::Command::kAbort);
  for (const Frame& f : map.frames) {
    EXPECT_TRUE(f.cam_from_world.translation.allFinite());
  }
}

// Final points for another number of points than the cluster owns.
TEST_F(DpbaLoopTest, FinalPointsThatDoNotFitNameWorkerAndCluster) {
  Map map = ReadTinyMap();
  InProcessNetwork network(3);
  FilterMessages<proto::FinalPoints>(&network, 2, 0, Tag::kFinalPoints,
                                     [](proto::FinalPoints* points) {
                                       points->clusters[0].points.pop_back();
                                     });
  WorkerThreads workers(&network);
  const std::string error =
      RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map);
  EXPECT_EQ(error.rfind("worker 2: cluster 1 sent ", 0), 0u) << error;
  workers.Stop(proto::Command::kAbort);
}

// A worker-wide error in the finish (the final command names a cluster the
// worker does not hold) arrives in the final points' error field.
TEST_F(DpbaLoopTest, WorkerErrorInTheFinishNamesTheWorker) {
  Map map = ReadTinyMap();
  InProcessNetwork network(3);
  FilterMessages<proto::IterationCommand>(
      &network, 0, 1, Tag::kIterationCommand,
      [](proto::IterationCommand* command) {
        if (command->action == proto::IterationAction::kFinish) {
          command->clusters[0].cluster = 7;
        }
      });
  WorkerThreads workers(&network);
  EXPECT_EQ(RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map),
            "worker 1: cluster 7 is not held by this worker");
  workers.Stop(proto::Command::kAbort);
}

// A reply that does not decode is an error outside the reply path: the
// master throws a CommError naming the message, and (as dpba_master does
// inside the exchange) ends the job, which ends every worker.
TEST_F(DpbaLoopTest, ReplyThatDoesNotDecodeEndsTheJob) {
  Map map = ReadTinyMap();
  InProcessNetwork network(4);
  network.SetSendFilter(3, [](int, Tag tag, std::string* bytes) {
    if (tag == Tag::kIterationReply) bytes->resize(bytes->size() / 2);
  });
  WorkerThreads workers(&network);
  const std::string error =
      RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map);
  EXPECT_EQ(error.rfind("iteration_reply message (tag ", 0), 0u) << error;
  EXPECT_NE(error.find("from rank 3"), std::string::npos) << error;
  ASSERT_TRUE(network.rank(0).in_exchange());
  EXPECT_THROW(network.rank(0).Abort(1), InProcessAbort);
  workers.Join();
  for (int r = 1; r <= 3; ++r) EXPECT_EQ(workers.exit_code(r), 1) << r;
}

// A worker that ends without a word after its setup: the master's receive
// from it fails instead of waiting.
TEST_F(DpbaLoopTest, WorkerThatEndsIsFoundByTheMaster) {
  Map map = ReadTinyMap();
  InProcessNetwork network(3);
  WorkerThreads workers(&network, [](proto::Communicator& comm) {
    if (comm.rank() != 2) return false;
    comm.Recv<proto::ControlMessage>(0, Tag::kControl);  // kSolve
    return true;
  });
  const std::string error =
      RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map);
  EXPECT_NE(error.find("rank 2 has ended"), std::string::npos) << error;
  EXPECT_THROW(network.rank(0).Abort(1), InProcessAbort);
  workers.Join();
  EXPECT_EQ(workers.exit_code(1), 1);
}

// An image file that is gone after the map was read is found before the
// exchange starts: the workers are still in their control loop.
TEST_F(DpbaLoopTest, ImageThatVanishedIsFoundBeforeTheExchange) {
  Map map = ReadTinyMap();
  const test_support::ScopedTempDir copy("dpba_loop_test_copy");
  fs::copy(map.directory, copy.path(), fs::copy_options::recursive);
  map.directory = copy.path().string();
  const std::string vanished = map.directory + "/" + map.frames[5].image;
  fs::remove(vanished);
  InProcessNetwork network(3);
  WorkerThreads workers(&network);
  const std::string error =
      RunDpbaOn(&network, Options(), DecomposeTinyMap(map), &map);
  EXPECT_NE(error.find(vanished), std::string::npos) << error;
  EXPECT_NE(error.find("does not exist"), std::string::npos) << error;
  EXPECT_FALSE(network.rank(0).in_exchange());
  workers.Stop(proto::Command::kAbort);
  EXPECT_EQ(workers.exit_code(1), 1);
}

// dpba_master's rank 0 (RunMaster) with its workers in one process: a whole
// run, and a worker that cannot serve the run because the configure message
// carries another protocol version, found before anything else is sent.
int RunMasterOn(InProcessNetwork* network, const std::string& config) {
  std::vector<std::string> args = {"dpba_master", config};
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  return RunMaster(static_cast<int>(argv.size()), argv.data(),
                   network->rank(0));
}

TEST_F(DpbaLoopTest, MasterRunsWithItsWorkersInOneProcess) {
  const test_support::ScopedTempDir out("dpba_loop_test_out");
  const std::string config = out.File("config.yaml");
  std::ofstream(config) << "map: " << dir_->File("map")
                        << "\noutput: " << out.File("out")
                        << "\ndpba:\n  max_outer_iterations: 3\n";
  InProcessNetwork network(4);
  WorkerThreads workers(&network);
  EXPECT_EQ(RunMasterOn(&network, config), 0);
  workers.Join();
  for (int r = 1; r <= 3; ++r) EXPECT_EQ(workers.exit_code(r), 0) << r;
  EXPECT_TRUE(fs::is_regular_file(out.File("out/metrics.json")));
  EXPECT_TRUE(fs::is_regular_file(out.File("out/convergence.csv")));
}

TEST_F(DpbaLoopTest, MasterFindsAWorkerOfAnotherProtocolVersion) {
  const test_support::ScopedTempDir out("dpba_loop_test_out");
  const std::string config = out.File("config.yaml");
  std::ofstream(config) << "map: " << dir_->File("map")
                        << "\noutput: " << out.File("out") << "\n";
  InProcessNetwork network(3);
  FilterMessages<proto::ControlMessage>(
      &network, 0, 1, Tag::kControl, [](proto::ControlMessage* control) {
        if (control->command == proto::Command::kConfigure) {
          control->version = proto::kProtocolVersion + 1;
        }
      });
  WorkerThreads workers(&network);
  testing::internal::CaptureStderr();
  EXPECT_EQ(RunMasterOn(&network, config), 1);
  const std::string stderr_text = testing::internal::GetCapturedStderr();
  workers.Join();
  EXPECT_NE(stderr_text.find("dpba_master: error: worker 1 failed: control "
                             "message (tag 1) from rank 0: protocol version " +
                             std::to_string(proto::kProtocolVersion + 1)),
            std::string::npos)
      << stderr_text;
  EXPECT_EQ(workers.exit_code(1), 1);
  EXPECT_EQ(workers.exit_code(2), 1);
  EXPECT_FALSE(fs::exists(out.File("out/metrics.json")));
}

}  // namespace
}  // namespace dpba
