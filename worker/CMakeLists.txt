add_library(dpba_worker STATIC local_solver.cc worker.cc)
target_link_libraries(dpba_worker PUBLIC dpba_proto dpba_partition)
