# Add a source here once the file exists.
add_library(dpba_common STATIC
  augmentation.cc
  camera.cc
  config.cc
  error.cc
  evaluation.cc
  file_util.cc
  frame_manifold.cc
  geometry.cc
  image.cc
  logging.cc
  map.cc
  map_io.cc
  map_stats.cc
  memory.cc
  pba.cc
  photometric_problem.cc
  photometric_residual.cc
  pgo.cc
  trajectory.cc
)
target_include_directories(dpba_common PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(dpba_common PUBLIC
  Eigen3::Eigen Ceres::ceres ${OpenCV_LIBS} spdlog::spdlog yaml-cpp)
