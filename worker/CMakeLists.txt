add_library(dpba_worker STATIC worker.cc)
target_link_libraries(dpba_worker PUBLIC dpba_proto)
