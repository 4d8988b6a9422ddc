#include "common/map/observation_graph.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/map/map_stats.h"

namespace dpba {
namespace {

// Frames 10..15 (positions 0..5), each hosting point 100 + k. Observations:
// point 0 in frames 1, 2 and (loop) 4; point 1 in 0 and 2; point 3 in 4;
// frame 5 is unconnected.
Map MakeMap() {
  Map map;
  for (int k = 0; k < 6; ++k) {
    Frame frame;
    frame.id = 10 + k;
    map.frames.push_back(frame);
    Point point;
    point.id = 100 + k;
    point.host = 10 + k;
    point.inv_dist_host = 1.0;
    map.points.push_back(point);
  }
  map.observations = {{100, 11}, {100, 12}, {100, 14},
                      {101, 10}, {101, 12}, {103, 14}};
  map.RebuildIndex();
  return map;
}

int64_t Residuals(const ObservationGraph& graph, int64_t i, int64_t j) {
  for (const ObservationGraphEdge& edge : graph.edges(i)) {
    if (edge.neighbor == j) return edge.num_residuals;
  }
  return 0;
}

TEST(ObservationGraph, ResolvesIdsToPositionsInMapOrder) {
  const ObservationGraph graph(MakeMap());
  EXPECT_EQ(graph.num_frames(), 6);
  EXPECT_EQ(graph.num_points(), 6);
  EXPECT_EQ(graph.point_hosts(), (std::vector<int64_t>{0, 1, 2, 3, 4, 5}));
  ASSERT_EQ(graph.observations().size(), 6u);
  EXPECT_EQ(graph.observations()[3].point, 1);
  EXPECT_EQ(graph.observations()[3].target, 0);
  EXPECT_EQ(std::vector<int64_t>(graph.targets_begin(0), graph.targets_end(0)),
            (std::vector<int64_t>{1, 2, 4}));
  EXPECT_EQ(graph.targets_begin(2), graph.targets_end(2));
  EXPECT_TRUE(graph.HasObservation(1, 2));
  EXPECT_FALSE(graph.HasObservation(1, 3));
}

TEST(ObservationGraph, EdgesCountResidualsBothWaysAndAreSorted) {
  const ObservationGraph graph(MakeMap());
  // {0, 1}: point 0 in 1 and point 1 in 0.
  EXPECT_EQ(Residuals(graph, 0, 1), 2);
  EXPECT_EQ(Residuals(graph, 1, 0), 2);
  EXPECT_EQ(Residuals(graph, 0, 4), 1);
  EXPECT_EQ(Residuals(graph, 3, 4), 1);
  EXPECT_EQ(Residuals(graph, 0, 3), 0);
  EXPECT_EQ(graph.num_edges(), 5);  // {0,1} {0,2} {0,4} {1,2} {3,4}
  EXPECT_TRUE(graph.Adjacent(2, 0));
  EXPECT_FALSE(graph.Adjacent(2, 4));
  for (int64_t i = 0; i < graph.num_frames(); ++i) {
    for (int64_t j = 0; j < graph.num_frames(); ++j) {
      EXPECT_EQ(graph.SharedResiduals(i, j), Residuals(graph, i, j))
          << i << ", " << j;
    }
  }
  for (int64_t i = 0; i < graph.num_frames(); ++i) {
    const auto& edges = graph.edges(i);
    for (size_t k = 1; k < edges.size(); ++k) {
      EXPECT_LT(edges[k - 1].neighbor, edges[k].neighbor);
    }
  }
}

TEST(ObservationGraph, LabelsComponentsInFrameOrder) {
  const ObservationGraph graph(MakeMap());
  int64_t num_components = 0;
  EXPECT_EQ(graph.ComponentLabels(&num_components),
            (std::vector<int64_t>{0, 0, 0, 0, 0, 1}));
  EXPECT_EQ(num_components, 2);
  const MapStats stats = ComputeMapStats(MakeMap());
  EXPECT_EQ(stats.num_graph_edges, 5);
  EXPECT_EQ(stats.num_graph_components, 2);
  EXPECT_EQ(stats.largest_component_frames, 5);
}

TEST(ObservationGraph, UnknownIdsAreErrorsNamingThem) {
  Map map = MakeMap();
  map.observations.push_back({100, 99});
  try {
    ObservationGraph graph(map);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(
        std::string(e.what()).find("observation 6 (point 100, target 99)"),
        std::string::npos)
        << e.what();
  }
  map = MakeMap();
  map.points[2].host = 77;
  map.RebuildIndex();
  try {
    ObservationGraph graph(map);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(
        std::string(e.what()).find("point 102 names unknown host frame 77"),
        std::string::npos)
        << e.what();
  }
}

TEST(Map, StaleIndexIsAnErrorNotAWrongAnswer) {
  Map map = MakeMap();
  EXPECT_EQ(map.FrameIndex(12), 2);
  EXPECT_EQ(map.FrameById(12).id, 12);
  EXPECT_THROW(map.FrameById(99), std::out_of_range);
  // Grown without a rebuild.
  map.frames.push_back(Frame{});
  map.frames.back().id = 16;
  EXPECT_THROW(map.FrameIndex(12), std::logic_error);
  map.RebuildIndex();
  EXPECT_EQ(map.FrameIndex(16), 6);
  // Reordered without a rebuild.
  std::swap(map.points[0], map.points[1]);
  EXPECT_THROW(map.PointIndex(100), std::logic_error);
  map.RebuildIndex();
  EXPECT_EQ(map.PointIndex(100), 1);
  // Never indexed.
  Map fresh;
  fresh.frames.push_back(Frame{});
  EXPECT_THROW(fresh.FrameIndex(0), std::logic_error);
}

}  // namespace
}  // namespace dpba
