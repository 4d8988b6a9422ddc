include(GoogleTest)

# tests/support/: what the tests and the benchmarks share, once each
# (temporary directories, cameras, the rendered sphere, the tiny synthetic
# scene, assertions on option messages, the in-process transport; solvers.h:
# the two solvers as a test parameter; euroc_data.h: the shared EuRoC
# sequence and the skip without it).
add_library(dpba_test_support STATIC
  support/cameras.cc
  support/check_message.cc
  support/in_process_comm.cc
  support/photometric_test_scene.cc
  support/random_gauge.cc
  support/sphere_scene.cc
  support/temp_dir.cc
  support/tiny_scene.cc)
target_link_libraries(dpba_test_support PUBLIC dpba_synth_lib dpba_partition dpba_proto
  GTest::gtest)

# tests/proto/: sample values of what the messages carry, and field by
# field expectations on them.
add_library(dpba_proto_samples STATIC proto/samples.cc)
target_link_libraries(dpba_proto_samples PUBLIC dpba_proto GTest::gtest)

# dpba_add_test(<name> <sources>... LINK <libraries>...): a GoogleTest
# binary linked with the project libraries it tests and dpba_test_support;
# its tests are registered with CTest one by one.
function(dpba_add_test name)
  cmake_parse_arguments(PARSE_ARGV 1 TEST "" "" "LINK")
  add_executable(${name} ${TEST_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${TEST_LINK} dpba_test_support
    GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    DPBA_SHARED_DATA_DIR="${DPBA_SHARED_DATA_DIR}"
    DPBA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# One line per test binary (add yours once its sources exist):
dpba_add_test(geometry_test common/geometry_test.cc LINK dpba_geometry)
dpba_add_test(evaluation_test common/evaluation_test.cc LINK dpba_map)
dpba_add_test(dpba_eval_test tools/dpba_eval_test.cc LINK dpba_map)
add_dependencies(dpba_eval_test dpba_eval)
dpba_add_test(config_test common/config_test.cc LINK dpba_master_lib)
dpba_add_test(messages_test proto/messages_test.cc LINK dpba_proto_samples)
dpba_add_test(serialize_test proto/serialize_test.cc LINK dpba_proto_samples)
dpba_add_test(camera_test common/camera_test.cc LINK dpba_geometry)
dpba_add_test(image_test common/image_test.cc LINK dpba_geometry)
dpba_add_test(map_io_test common/map_io_test.cc LINK dpba_map)
dpba_add_test(map_read_test common/map_read_test.cc LINK dpba_map)
dpba_add_test(map_spill_test common/map_spill_test.cc LINK dpba_map)
dpba_add_test(trajectory_test common/trajectory_test.cc LINK dpba_map)
dpba_add_test(augmentation_test common/augmentation_test.cc LINK dpba_stages)
dpba_add_test(pgo_test common/pgo_test.cc LINK dpba_stages)
dpba_add_test(synth_test common/synth_test.cc common/odometry_drift_test.cc
  LINK dpba_synth_lib)
add_dependencies(synth_test dpba_synth)
dpba_add_test(photometric_residual_test common/photometric_residual_test.cc LINK dpba_photometric)
dpba_add_test(photometric_cost_test common/photometric_cost_test.cc LINK dpba_photometric)
dpba_add_test(native_solver_test common/native_solver_test.cc LINK dpba_photometric dpba_synth_lib)
dpba_add_test(armijo_line_search_test common/armijo_line_search_test.cc LINK dpba_photometric)

# The benchmark programs' --help and usage errors (no benchmark runs).
add_test(NAME bench_cli
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_cli_test.sh"
          "${PROJECT_BINARY_DIR}/bin")
# bench/dpba_memory.sh and bench/dpba_convergence.sh on the tiny scene.
add_test(NAME dpba_bench_scripts
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/bench/dpba_bench_scripts_test.sh"
          "${PROJECT_BINARY_DIR}/bin" "${CMAKE_CURRENT_BINARY_DIR}/dpba_bench_scripts_test")
set_tests_properties(dpba_bench_scripts PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# End-to-end: mpirun -np 1 and 3 dpba_master on a generated scene, and clean
# failures on bad input.
add_test(NAME dpba_master_end_to_end
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/master/dpba_master_test.sh"
          "${PROJECT_BINARY_DIR}/bin" "${CMAKE_CURRENT_BINARY_DIR}/dpba_master_test")
set_tests_properties(dpba_master_end_to_end PROPERTIES TIMEOUT 600)
# Coarse to fine from a start several pixels off: pba on the small preset,
# dpba on the tiny one.
add_test(NAME pyramid
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/master/pyramid_test.sh"
          "${PROJECT_BINARY_DIR}/bin" "${CMAKE_CURRENT_BINARY_DIR}/pyramid_test")
set_tests_properties(pyramid PROPERTIES TIMEOUT 900)
add_test(NAME dpba_faults
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/master/dpba_faults_test.sh"
          "${PROJECT_BINARY_DIR}/bin" "${CMAKE_CURRENT_BINARY_DIR}/dpba_faults_test")
set_tests_properties(dpba_faults PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# The message framing between two ranks in 7-byte chunks, and its errors.
add_executable(chunked_transfer_test proto/chunked_transfer_test.cc)
target_link_libraries(chunked_transfer_test PRIVATE dpba_proto_samples)
add_test(NAME chunked_transfer
  COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe
          $<TARGET_FILE:chunked_transfer_test>)
set_tests_properties(chunked_transfer PROPERTIES TIMEOUT 60 ENVIRONMENT
  "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
dpba_add_test(photometric_problem_test common/photometric_problem_test.cc LINK dpba_stages dpba_synth_lib)
dpba_add_test(pba_test common/pba_test.cc LINK dpba_stages dpba_synth_lib)
dpba_add_test(pipeline_test master/pipeline_test.cc LINK dpba_master_lib dpba_synth_lib)
dpba_add_test(message_checks_test worker/message_checks_test.cc LINK dpba_master_lib dpba_proto_samples)
dpba_add_test(dpba_loop_test master/dpba_loop_test.cc LINK dpba_master_lib dpba_synth_lib)
dpba_add_test(clustering_test common/clustering_test.cc LINK dpba_partition)
dpba_add_test(observation_graph_test common/observation_graph_test.cc LINK dpba_map)
dpba_add_test(provenance_test common/provenance_test.cc LINK dpba_map)
dpba_add_test(progress_test common/progress_test.cc LINK dpba_util)
dpba_add_test(memory_test common/memory_test.cc LINK dpba_util)
dpba_add_test(decomposition_test common/decomposition_test.cc LINK dpba_partition dpba_stages dpba_synth_lib)
dpba_add_test(consensus_test common/consensus_test.cc LINK dpba_partition)
dpba_add_test(local_update_test common/local_update_test.cc LINK dpba_partition dpba_stages dpba_synth_lib)
dpba_add_test(config_reference_test master/config_reference_test.cc
  LINK dpba_master_lib)
target_compile_definitions(config_reference_test PRIVATE
  DPBA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# tools/dpba_plot.py on a fabricated run output.
add_test(NAME dpba_plot
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/tools/dpba_plot_test.sh"
          "${PROJECT_SOURCE_DIR}/tools" "${CMAKE_CURRENT_BINARY_DIR}")
# import/: EuRoC calibration, image lists and poses, depth images,
# stereo depth (on the shared EuRoC data when present), the map's options.
dpba_add_test(import_test import/euroc_calibration_test.cc
  import/image_sequence_test.cc import/keyframe_depth_test.cc
  import/stereo_depth_test.cc import/map_builder_test.cc
  import/sequence_readers_test.cc LINK dpba_import_lib)
# import/loop_closure.h: candidates, PnP through radtan, and the
# EuRoC loops against the ground truth (when the data is present).
dpba_add_test(loop_closure_test import/loop_closure_test.cc LINK dpba_import_lib)
dpba_add_test(dpba_import_test import/dpba_import_test.cc LINK dpba_import_lib)
add_dependencies(dpba_import_test dpba_import)
# dpba_import on TUM RGB-D fr1_rpy as published (when the data is present):
# keyframes, observations per point, loops per keyframe, one component; bad
# --tum and --euroc inputs.
dpba_add_test(published_layouts_test import/published_layouts_test.cc LINK dpba_import_lib)
add_dependencies(published_layouts_test dpba_import)
target_compile_definitions(published_layouts_test PRIVATE
  DPBA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# TUM RGB-D fr1_rpy through dpba_import and pba, from the ground truth and
# from a drifted start.
dpba_add_test(tum_pipeline_test import/tum_pipeline_test.cc)
add_dependencies(tum_pipeline_test dpba_import dpba_master)
target_compile_definitions(tum_pipeline_test PRIVATE
  DPBA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# EuRoC V1_01 through dpba_import, pgo, augment, pba and dpba (3 clusters).
dpba_add_test(euroc_pipeline_test import/euroc_pipeline_test.cc)
add_dependencies(euroc_pipeline_test dpba_import dpba_master)
target_compile_definitions(euroc_pipeline_test PRIVATE
  DPBA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(DPBA_FUZZ)
  add_subdirectory(fuzz)
endif()
