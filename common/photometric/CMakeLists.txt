# The photometric residual (eq. 2-3), the frame manifold, the Ceres problem,
# the whole map as a problem and the native LM solver (its line search and
# factorisation).
add_library(dpba_photometric STATIC armijo_line_search.cc frame_manifold.cc map_problem.cc
  native_solver.cc photometric_problem.cc photometric_residual.cc
  reduced_camera_factorization.cc)
target_include_directories(dpba_photometric PRIVATE "${CHOLMOD_INCLUDE_DIR}")
target_link_libraries(dpba_photometric PUBLIC dpba_map Ceres::ceres
  PRIVATE "${CHOLMOD_LIBRARY}")
