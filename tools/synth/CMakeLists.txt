find_package(OpenMP REQUIRED COMPONENTS CXX)

add_library(dpba_synth_lib STATIC
  odometry_drift.cc
  point_selection.cc
  scene.cc
  scene_generator.cc
  scene_generator_options.cc
)
target_link_libraries(dpba_synth_lib
  PUBLIC dpba_photometric
  PRIVATE OpenMP::OpenMP_CXX)
