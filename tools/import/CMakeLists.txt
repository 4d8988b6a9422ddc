# dpba_import: a map from a calibrated stereo sequence (EuRoC calibration,
# images and poses, stereo or depth-image depth of the selected points, loop
# closures).
add_library(dpba_import_lib STATIC
  euroc_calibration.cc
  image_sequence.cc
  keyframe_depth.cc
  loop_alignment.cc
  loop_closure.cc
  stereo_depth.cc
  stereo_map.cc
)
target_link_libraries(dpba_import_lib PUBLIC dpba_synth_lib dpba_map)
