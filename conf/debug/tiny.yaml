# @package _global_
# A few hundred particles and a few steps, for tests and smoke runs. The scene's own sizes
# come from debug_scene/tiny_<scene>.yaml (config.yaml selects it: each scene has its keys).
output:
  metrics_every: 0.001  # [s] simulated time between metrics rows
  output_times: [0.002, 0.005]  # [s]
