# Errors, files, options and their YAML form, logging, timers, memory.
add_library(dpba_util STATIC error.cc file_util.cc logging.cc memory.cc)
target_include_directories(dpba_util PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(dpba_util PUBLIC spdlog::spdlog yaml-cpp)
