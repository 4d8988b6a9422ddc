add_library(dpba_proto STATIC messages.cc mpi_comm.cc)
target_link_libraries(dpba_proto PUBLIC dpba_util cereal::cereal MPI::MPI_CXX)
