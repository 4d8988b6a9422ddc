# An example run config; every key is listed with its default in the README
# and written out in full to <output>/config.yaml by each run.
map: ../../out/demo/map     # input map directory (relative to this file)
output: ../../out/example   # output directory
logging:
  level: info               # trace | debug | info | warn | error
evaluation:
  align: sim3               # sim3 (paper eq. 14) | se3
  max_time_difference: 0.01 # s
