# @package _global_
# The 3D dynamic ISPH ABC flow (docs/metrics.md §3.6, docs/isph.md §10.3) for none, a fixed lambda,
# the paper's adaptive lambda and the automatic regularizer (kalman), to t = 0.4 s (~1.5 min a
# run on 2 CPU cores); the 3D row of docs/results.md. python -m taichi_sph2 experiment=abc_dynamic
defaults:
  - override /scene: abc_flow
study: abc_dynamic
scene:
  t_end: 0.4  # [s] past the kappa(M) burst of the kinematic run (t ~ 0.35 s)
output:
  output_times: [0.1, 0.2, 0.3, 0.4]  # [s]
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      regularizer: none,fixed_lam1e-4,adaptive_paper,adaptive
