# Primary config of `python -m taichi_sph2`. Groups mirror the code: scene/, regularizer/.
defaults:
  - scene: taylor_green_kinematic
  - regularizer: none
  - _self_

study: ${scene.name}
kernel: wendland_c2
runtime:
  arch: cpu
  precision: f64
  cpu_max_num_threads: null
  offline_cache: true

hydra:
  run:
    dir: runs/${study}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: runs/${study}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    env_set:
      TI_SKIP_VERSION_CHECK: "ON"
