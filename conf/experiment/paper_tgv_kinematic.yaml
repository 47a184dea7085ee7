# @package _global_
# The kinematic surrogate of the paper's experiment (docs/metrics.md §3.2) for every regularizer,
# to t = 2 s (the full inverse breaks down near 0.29 s).
defaults:
  - override /scene: taylor_green_kinematic
study: paper_tgv_kinematic
scene:
  t_end: 2.0  # [s]
output:
  output_times: [0.1, 0.2, 0.29, 0.4, 0.5, 0.75, 1.0, 1.5, 2.0]  # [s]
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      regularizer: none,fixed_lam1e-6,fixed_lam1e-5,fixed_lam1e-4,fixed_lam1e-3,fixed_lam1e-2,fixed_lam1e-1,adaptive_paper,kalman,tsvd,det_blend,evidence,gcv
