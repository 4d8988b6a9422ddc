add_library(dpba_proto STATIC communicator.cc messages.cc mpi_comm.cc)
# dpba_partition for the cluster problems the messages carry (serialize.h).
target_link_libraries(dpba_proto PUBLIC dpba_util dpba_partition cereal::cereal
  MPI::MPI_CXX)
