# The real-image front end (docs/import.md): a map from a calibrated image
# sequence with stereo or depth images, its keyframes, points, observations
# and loop closures. dpba_import (tools/) is a thin program over it.
add_library(dpba_import_lib STATIC
  euroc_calibration.cc
  euroc_sequence.cc
  image_sequence.cc
  keyframe_depth.cc
  keyframe_selection.cc
  loop_alignment.cc
  loop_closure.cc
  map_builder.cc
  stereo_depth.cc
  tum_sequence.cc
)
# dpba_photometric: the host patches of the loops' direct alignment.
target_link_libraries(dpba_import_lib PUBLIC dpba_photometric)
