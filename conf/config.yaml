# Primary config of `python -m taichi_sph2`. Groups mirror the code (scene/ declares its
# effects, regularizer/, kernel/, time/, output/, runtime/, neighbors/); experiment/, sweep/
# and debug/ are optional overlays.
defaults:
  - _self_        # first: an experiment's own `study:` (and any group) overrides the values below
  - scene: taylor_green
  - regularizer: none
  - kernel: wendland_c2
  - time: fixed
  - output: default
  - runtime: cpu
  - neighbors: cell_list
  - experiment: null
  - sweep: null
  - debug: null
  - optional debug_scene@scene: ${debug}_${scene}  # debug=tiny: the scene's own tiny sizes
  - launcher: null
  - override hydra/help: taichi_sph2

study: ${scene.name}

hydra:
  callbacks:
    run_dir_guard:   # refuse a reused run/sweep dir; summary of out-of-process sweeps
      _target_: taichi_sph2.callbacks.RunDirGuard
  run:
    dir: runs/${study}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: runs/${study}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    name: taichi_sph2   # log file and SLURM job name
    env_set:
      TI_SKIP_VERSION_CHECK: "ON"
      ENABLE_TAICHI_HEADER_PRINT: "0"
      OPENBLAS_NUM_THREADS: "1"
