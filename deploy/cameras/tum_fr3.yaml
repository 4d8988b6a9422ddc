# TUM RGB-D benchmark (Sturm et al., IROS 2012), Freiburg 3 Asus Xtion: its
# colour images are published undistorted, so the camera is a pinhole with
# the published intrinsics. dpba_import --tum DIR --calibration THIS.
camera:
  model: pinhole
  width: 640
  height: 480
  intrinsics: [535.4, 539.2, 320.1, 247.6]
  distortion: []
