# Clustering of the host frames (suppl. A), the decomposition into cluster
# problems (eq. 4-6), the consensus step (eq. 10-13, 22-37) and a cluster's
# local update (eq. 9). LEMON's network simplex (Debian's liblemon-dev ships
# a config file, no imported target) and METIS stay private to it.
add_library(dpba_partition STATIC clustering.cc consensus.cc
  decomposition.cc local_update.cc)
target_link_libraries(dpba_partition PUBLIC dpba_photometric)
find_package(lemon CONFIG REQUIRED)
find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY metis REQUIRED)
target_include_directories(dpba_partition PRIVATE ${LEMON_INCLUDE_DIRS}
  ${METIS_INCLUDE_DIR})
target_link_libraries(dpba_partition PRIVATE ${LEMON_LIBRARIES}
  ${METIS_LIBRARY})
