# Add a source here once the file exists.
add_library(dpba_common STATIC
  camera.cc
  error.cc
)
target_include_directories(dpba_common PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(dpba_common PUBLIC
  Eigen3::Eigen Ceres::ceres ${OpenCV_LIBS} spdlog::spdlog yaml-cpp)
