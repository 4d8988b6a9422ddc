cmake_minimum_required(VERSION 3.18)
project(dpba VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# AddressSanitizer and UndefinedBehaviorSanitizer on every target
# (deploy/sanitize_tests.sh); any UB report ends the process.
option(DPBA_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(DPBA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The libFuzzer harnesses (tests/fuzz/, deploy/fuzz.sh), clang only: every
# target instrumented for coverage, with AddressSanitizer and
# UndefinedBehaviorSanitizer; build the target fuzz_harnesses.
option(DPBA_FUZZ "Build the libFuzzer harnesses (clang)" OFF)
if(DPBA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DPBA_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d)
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(cereal REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(GTest REQUIRED)
# CHOLMOD (SuiteSparse), one of the native solver's factorisations.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)

# Real data beside the project (EuRoC, evo references); tests skip without it.
set(DPBA_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Directory with the shared test data")

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

enable_testing()
add_subdirectory(common)
add_subdirectory(proto)
add_subdirectory(worker)
add_subdirectory(master)
add_subdirectory(import)
add_subdirectory(tools)
add_subdirectory(tests)
add_subdirectory(bench)
