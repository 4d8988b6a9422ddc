include(GoogleTest)

# dpba_add_test(<name> <sources>...): a GoogleTest binary linked with the
# project libraries; its tests are registered with CTest one by one.
function(dpba_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE dpba_common GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    DPBA_SHARED_DATA_DIR="${DPBA_SHARED_DATA_DIR}"
    DPBA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# One line per test binary (add yours once its sources exist):
dpba_add_test(geometry_test common/geometry_test.cc)
dpba_add_test(evaluation_test common/evaluation_test.cc)
dpba_add_test(dpba_eval_test tools/dpba_eval_test.cc)
add_dependencies(dpba_eval_test dpba_eval)
dpba_add_test(config_test common/config_test.cc)
dpba_add_test(messages_test proto/messages_test.cc)
target_link_libraries(messages_test PRIVATE dpba_proto)
dpba_add_test(camera_test common/camera_test.cc)
dpba_add_test(image_test common/image_test.cc)
dpba_add_test(map_io_test common/map_io_test.cc)
dpba_add_test(map_read_test common/map_read_test.cc)
dpba_add_test(trajectory_test common/trajectory_test.cc)
dpba_add_test(augmentation_test common/augmentation_test.cc)
dpba_add_test(pgo_test common/pgo_test.cc)
dpba_add_test(synth_test tools/synth_test.cc)
target_link_libraries(synth_test PRIVATE dpba_synth_lib)
dpba_add_test(photometric_residual_test common/photometric_residual_test.cc
  common/photometric_test_scene.cc)
dpba_add_test(photometric_cost_test common/photometric_cost_test.cc
  common/photometric_test_scene.cc)

# End-to-end: mpirun -np 1 and 3 dpba_master on a generated scene, and clean
# failures on bad input.
add_test(NAME dpba_master_end_to_end
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/master/dpba_master_test.sh"
          "${PROJECT_BINARY_DIR}/bin" "${CMAKE_CURRENT_BINARY_DIR}/dpba_master_test")
set_tests_properties(dpba_master_end_to_end PROPERTIES TIMEOUT 600)
dpba_add_test(photometric_problem_test common/photometric_problem_test.cc)
target_link_libraries(photometric_problem_test PRIVATE dpba_synth_lib)
dpba_add_test(pba_test common/pba_test.cc)
target_link_libraries(pba_test PRIVATE dpba_synth_lib)
dpba_add_test(pipeline_test master/pipeline_test.cc)
target_link_libraries(pipeline_test PRIVATE dpba_master_lib dpba_synth_lib)
dpba_add_test(clustering_test common/clustering_test.cc)
dpba_add_test(decomposition_test common/decomposition_test.cc)
target_link_libraries(decomposition_test PRIVATE dpba_synth_lib)
