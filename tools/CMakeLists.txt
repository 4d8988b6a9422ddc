add_executable(dpba_eval dpba_eval.cc)
target_link_libraries(dpba_eval PRIVATE dpba_common)
