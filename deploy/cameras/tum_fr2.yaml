# TUM RGB-D benchmark (Sturm et al., IROS 2012), Freiburg 2 Kinect, the
# published calibration of the colour camera for images as stored (OpenCV's
# plumb-bob model: k1 k2 p1 p2 k3). dpba_import --tum DIR --calibration THIS.
camera:
  model: radtan
  width: 640
  height: 480
  intrinsics: [520.9, 521.0, 325.1, 249.7]
  distortion: [0.2312, -0.7849, -0.0033, -0.0001, 0.9172]
