# Errors, files, options and their YAML form, YAML files, the command line,
# logging, timers, progress lines, memory, the checkpoint signal.
find_package(CLI11 CONFIG REQUIRED)
add_library(dpba_util STATIC cli.cc error.cc file_util.cc logging.cc
  memory.cc progress.cc signals.cc yaml_file.cc)
target_include_directories(dpba_util PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(dpba_util PUBLIC spdlog::spdlog yaml-cpp CLI11::CLI11)
