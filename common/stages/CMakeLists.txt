# The central pipeline's stages: PGO (sec. 3.1), augmentation (sec. 3.2),
# central pba (sec. 3.4).
add_library(dpba_stages STATIC augmentation.cc pba.cc pgo.cc)
target_link_libraries(dpba_stages PUBLIC dpba_photometric)
