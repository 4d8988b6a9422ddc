# The map, its file format, trajectories, statistics, the observation graph
# and the ATE evaluation.
add_library(dpba_map STATIC evaluation.cc map.cc map_io.cc map_spill.cc map_stats.cc
  observation_graph.cc trajectory.cc)
target_link_libraries(dpba_map PUBLIC dpba_geometry)
