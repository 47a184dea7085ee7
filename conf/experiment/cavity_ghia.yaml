# @package _global_
# The lid-driven cavity against Ghia, Ghia & Shin (1982) (issue #18, docs/walls.md §5):
# Re = 100 and 1000 at two resolutions for the main regularizers (16 runs), CFL time step,
# each to its steady state or t_end.  python -m taichi_sph2 experiment=cavity_ghia
defaults:
  - override /scene: cavity
  - override /time: cfl
study: cavity_ghia
scene:
  t_end: 60.0                    # [s] Re = 1000 needs longer than Re = 100 to settle
time:
  c_cfl: 0.1                     # [-] Re = 1000 diverges at the default 0.25 (docs/walls.md §5.3)
output:
  metrics_every: 0.1             # [s] simulated time between metrics rows
  output_times: [5.0, 10.0, 20.0, 40.0, 60.0]  # [s] snapshots
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      scene.re: 100,1000
      scene.dx: 0.02,0.01
      regularizer: none,fixed_lam1e-4,adaptive_paper,adaptive
