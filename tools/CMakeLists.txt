# Thin programs over the libraries.
add_executable(dpba_eval dpba_eval.cc)
target_link_libraries(dpba_eval PRIVATE dpba_map)
add_executable(dpba_synth dpba_synth.cc)
target_link_libraries(dpba_synth PRIVATE dpba_synth_lib)
add_executable(dpba_import dpba_import.cc)
target_link_libraries(dpba_import PRIVATE dpba_import_lib dpba_drift)
