# SE(3)/Sim(3), camera models, images with interpolation, DSO's point
# selection.
add_library(dpba_geometry STATIC camera.cc geometry.cc image.cc
  point_selection.cc)
target_link_libraries(dpba_geometry PUBLIC dpba_util Eigen3::Eigen
  ${OpenCV_LIBS})
