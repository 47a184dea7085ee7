# @package _global_
# The 3D kinematic ABC flow (docs/metrics.md §3.6, issue #15) for none, a fixed lambda, the
# paper's adaptive lambda and the automatic regularizer (kalman), to t = 1 s; the 3D row of
# docs/results.md. python -m taichi_sph2 experiment=abc_kinematic
defaults:
  - override /scene: abc_flow_kinematic
study: abc_kinematic
scene:
  t_end: 1.0  # [s]
output:
  output_times: [0.1, 0.2, 0.5, 1.0]  # [s]
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      regularizer: none,fixed_lam1e-4,adaptive_paper,adaptive
