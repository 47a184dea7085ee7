# @package _global_
# SLURM job array through submitit (pip install 'taichi_sph2[slurm]'). Edit partition/account
# for your cluster or override on the command line; the submitting shell blocks until the
# array finishes (run it in tmux or as a small job). Threads follow cpus_per_task.
defaults:
  - override /hydra/launcher: submitit_slurm
hydra:
  launcher:
    timeout_min: 120        # [min]
    cpus_per_task: 4        # [cores]
    mem_gb: 8               # [GB]
    nodes: 1                # [nodes]
    tasks_per_node: 1       # [tasks]
    partition: ${oc.env:SLURM_PARTITION,null}
    account: ${oc.env:SLURM_ACCOUNT,null}
    array_parallelism: 64   # [jobs running at once]
    setup:
      - export TI_SKIP_VERSION_CHECK=ON
  job:
    env_set:
      TI_CPU_MAX_NUM_THREADS: "4"  # [threads per job]
runtime:
  cpu_max_num_threads: 4  # [threads per job]
