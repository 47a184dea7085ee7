# @package _global_
# Local subprocesses through submitit (pip install 'taichi_sph2[slurm]'): each job a fresh
# process; no concurrency cap, so keep local sweeps small.
defaults:
  - override /hydra/launcher: submitit_local
hydra:
  launcher:
    timeout_min: 60   # [min]
    cpus_per_task: 1  # [cores]
runtime:
  cpu_max_num_threads: 1  # [threads per job]
