# Solver options for a map that dpba_import made from a TUM RGB-D sequence
# with its depth images (docs/import.md "pba on TUM RGB-D fr1_rpy"): run with
# them, `dpba_master deploy/configs/tum.yaml --set map=MAP --set output=OUT`,
# or append them to a run config. tests/import/tum_pipeline_test.cc uses them.
photometric:
  # As on EuRoC: residuals of tens of grey levels at the ground truth
  # (occlusions, motion blur) are dropped rather than weighted by Huber's
  # linear tail.
  outlier_threshold: 7
pba:
  max_iterations: 60
