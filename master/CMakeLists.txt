find_package(nlohmann_json 3 REQUIRED)
add_library(dpba_master_lib STATIC checkpoint.cc config.cc dpba.cc master.cc outputs.cc pipeline.cc
  run_report.cc worker_messages.cc)
target_link_libraries(dpba_master_lib PUBLIC dpba_stages dpba_partition
  dpba_worker dpba_proto nlohmann_json::nlohmann_json)
add_executable(dpba_master main.cc)
target_link_libraries(dpba_master PRIVATE dpba_master_lib)
