# Solver options for a map that dpba_import made from EuRoC V1_01 stereo
# images with its odometry-like drift (docs/import.md "Solver options for
# real images"): run with them, `dpba_master deploy/configs/euroc.yaml
# --set map=MAP --set output=OUT`, or append them to a run config.
# tests/tools/euroc_pipeline_test.cc and bench/euroc_pipeline.sh use them.
photometric:
  # DSO-like outlier rejection: at the ground truth many residuals on these
  # images are tens of grey levels (occlusions, viewpoint change), and
  # Huber's linear tail lets them bias pba (27.9 mm from the ground truth
  # with plain Huber, 8.1 mm with the threshold).
  outlier_threshold: 7
pgo:
  # Sqrt-information of the loops relative to the odometry: the drift's step
  # error (0.104 deg, 4.4 mm per axis) over the loops' error measured at the
  # ground truth (median 0.69 deg and 53 mm, 0.45 deg and 34 mm per axis).
  loop_rotation_weight: 0.23
  loop_translation_weight: 0.13
pba:
  # LM needs about 130 iterations with the threshold.
  max_iterations: 300
