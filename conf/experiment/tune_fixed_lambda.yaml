# @package _global_
# Tune the fixed ridge's lambda with Optuna (pip install 'taichi_sph2[optuna]') on a case of the
# oracle study (experiment=oracle_kinematic: kinematic TGV, h/dx = 1.2, k = pi): minimise the
# worst ERR lap v_x up to t = 0.5 s. The oracle study found the best fixed lambda per time
# afterwards; this finds one lambda for the whole interval. docs/automatic_regularizer.md
# ("Tuning a fixed lambda") compares the two.
#   python -m taichi_sph2 experiment=tune_fixed_lambda
defaults:
  - override /scene: taylor_green_kinematic
  - override /regularizer: fixed
  - override /hydra/sweeper: optuna
study: tune_fixed_lambda
scene:
  t_end: 0.5          # [s]
output:
  output_times: [0.1, 0.2, 0.29, 0.4, 0.5]   # [s]
  snapshots: false
objective:
  metric: err_lap_vx
  t: 0.5              # [s]
  reduce: max
hydra:
  mode: MULTIRUN
  sweeper:
    direction: minimize
    study_name: tune_fixed_lambda
    n_trials: 16
    n_jobs: 1
    sampler:
      seed: 0
    params:
      regularizer.lam: tag(log, interval(1.0e-8, 1.0e-1))   # [-]
