# TUM RGB-D benchmark (Sturm et al., IROS 2012), Freiburg 1 Kinect, the
# published calibration of the colour camera for images as stored (OpenCV's
# plumb-bob model: k1 k2 p1 p2 k3). dpba_import --tum DIR --calibration THIS.
camera:
  model: radtan
  width: 640
  height: 480
  intrinsics: [517.3, 516.5, 318.6, 255.3]
  distortion: [0.2624, -0.9531, -0.0054, 0.0026, 1.1633]
