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
