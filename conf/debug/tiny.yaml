# @package _global_
# A few hundred particles and a few steps, for tests and smoke runs.
scene:
  dx: 0.125             # [m] particle spacing (16 x 16 = 256 particles)
  t_end: 0.005          # [s]
  n: 12                 # [particles per axis] (static_disorder)
output:
  metrics_every: 0.001  # [s] simulated time between metrics rows
  output_times: [0.002, 0.005]  # [s]
