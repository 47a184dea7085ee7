# @package _global_
# Local parallel jobs (pip install 'taichi_sph2[joblib]'). Taichi threads per job are set so
# that n_jobs x threads = cores (2 on the reference machine).
defaults:
  - override /hydra/launcher: joblib
hydra:
  launcher:
    n_jobs: 2                    # [processes]
  job:
    env_set:
      TI_CPU_MAX_NUM_THREADS: "1"  # [threads per job]
runtime:
  cpu_max_num_threads: 1  # [threads per job]
