# @package _global_
# A few hundred particles and a few steps, for tests and smoke runs.
scene:
  dx: 0.125
  t_end: 0.005
  n: 12
output:
  metrics_every: 0.001
  output_times: [0.002, 0.005]
