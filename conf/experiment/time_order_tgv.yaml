# @package _global_
# The temporal convergence of the Taylor-Green scene's default scheme (issue #38): dx = 0.025
# (6400 particles) to t = 0.2 s, dt = 8e-3, 4e-3, 2e-3 and 1e-3, with the first-order positions
# (scheme/integrator=euler, every preset's default) and the predictor-corrector. ERR u against
# the exact solution, and the self-convergence of the particles' velocities and positions
# between each dt and dt/2 (the same particle in both runs), which the spatial error does not
# blur (about 25 min here):
#   python -m taichi_sph2 experiment=time_order_tgv
#   python benchmarks/time_order_tgv.py runs/time_order_tgv/<date>
defaults:
  - override /scene: taylor_green
study: time_order_tgv
scene:
  dx: 0.025
  t_end: 0.2
output:
  metrics_every: 0.04       # [s] a whole number of steps at every dt of the sweep
  output_times: [0.2]       # [s] the snapshot the self-convergence compares
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      scheme/integrator: euler,predictor_corrector
      time.dt: 8e-3,4e-3,2e-3,1e-3
