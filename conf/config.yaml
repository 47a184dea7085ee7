# Primary config of `python -m taichi_sph2`. Groups mirror the code (scene/ declares its
# effects, regularizer/, kernel/, time/, output/, runtime/, neighbors/); experiment/, sweep/
# and debug/ are optional overlays.
defaults:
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
  - launcher: null
  - _self_

study: ${scene.name}

hydra:
  run:
    dir: runs/${study}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: runs/${study}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    env_set:
      TI_SKIP_VERSION_CHECK: "ON"
      ENABLE_TAICHI_HEADER_PRINT: "0"
      OPENBLAS_NUM_THREADS: "1"
