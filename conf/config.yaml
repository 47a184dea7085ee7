# Primary config of `python -m taichi_sph2`. Groups mirror the code (scene/ declares its
# effects, regularizer/, kernel/, support/, projection/, hyperviscosity/, time/, output/,
# runtime/, neighbors/); experiment/, sweep/ and debug/ are optional overlays. support,
# projection and hyperviscosity below are every scene's defaults; scene=taylor_green (the
# default scene) overrides them with the scheme that carries its dynamic run (docs/isph.md §1.4),
# and a command-line choice overrides both.
defaults:
  - _self_        # first: an experiment's own `study:` (and any group) overrides the values below
  - regularizer: none
  - kernel: wendland_c2
  - time: fixed
  - output: default
  - runtime: cpu
  - neighbors: cell_list
  - support: fixed
  - projection: approximate
  - hyperviscosity: none
  - scene: taylor_green   # after the scheme's groups: the Taylor-Green scene chooses its own scheme
  - objective: default
  - experiment: null
  - sweep: null
  - debug: null
  - optional debug_scene@scene: ${debug}_${scene}  # debug=tiny: the scene's own tiny sizes
  - launcher: null
  - override hydra/help: taichi_sph2

study: ${scene.name}
# Continue a run (docs/metrics.md, "Checkpoint and restart"): a checkpoint file
# (<run>/checkpoints/step_<n>.npz) or a run directory (its latest checkpoint); the run goes on
# in that directory. auto: the run directory's latest checkpoint if it has one, else a fresh run.
restart: null

hydra:
  callbacks:
    run_dir_guard:   # refuse a reused run/sweep dir (but a restart's own); sweep summaries
      _target_: taichi_sph2.callbacks.RunDirGuard
  run:   # restart=PATH: the checkpoint's run directory
    dir: ${ts2_run_dir:${restart},'runs/${study}/${now:%Y-%m-%d_%H-%M-%S}'}
  output_subdir: ${ts2_output_subdir:${restart},.hydra}  # restart=PATH: .hydra/restart_<time>
  sweep:
    dir: runs/${study}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    name: taichi_sph2   # log file and SLURM job name
    env_set:
      TI_SKIP_VERSION_CHECK: "ON"
      ENABLE_TAICHI_HEADER_PRINT: "0"
      OPENBLAS_NUM_THREADS: "1"
