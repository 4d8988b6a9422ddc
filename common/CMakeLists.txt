# Add a source here once the file exists.
add_library(dpba_common STATIC
  augmentation.cc
  camera.cc
  clustering.cc
  config.cc
  decomposition.cc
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

# Clustering (suppl. A): LEMON's network simplex (Debian's liblemon-dev ships
# a config file, no imported target) and METIS.
find_package(lemon CONFIG REQUIRED)
find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY metis REQUIRED)
target_include_directories(dpba_common PRIVATE ${LEMON_INCLUDE_DIRS}
  ${METIS_INCLUDE_DIR})
target_link_libraries(dpba_common PRIVATE ${LEMON_LIBRARIES} ${METIS_LIBRARY})
