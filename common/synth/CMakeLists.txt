find_package(OpenMP REQUIRED COMPONENTS CXX)

# The seeded odometry-like drift of a trajectory, for testing against
# ground truth: the synthetic scenes and dpba_import's drift.* options.
add_library(dpba_drift STATIC odometry_drift.cc)
target_link_libraries(dpba_drift PUBLIC dpba_geometry)

# Synthetic scenes rendered from a procedural room.
add_library(dpba_synth_lib STATIC
  scene.cc
  scene_generator.cc
  scene_generator_options.cc
)
target_link_libraries(dpba_synth_lib
  PUBLIC dpba_photometric dpba_drift
  PRIVATE OpenMP::OpenMP_CXX)
