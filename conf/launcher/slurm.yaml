# @package _global_
# SLURM job array through submitit (pip install 'taichi_sph2[slurm]'). Edit partition/account
# for your cluster or override on the command line; the submitting shell blocks until the
# array finishes (run it in tmux or as a small job). Threads follow cpus_per_task.
#
# Jobs that hit the time limit continue from their last checkpoint (docs/metrics.md,
# "Checkpoint and restart"): signal_delay_s before the limit (and on preemption) SLURM sends
# submitit's signal (SIGUSR2); the run stops at a checkpoint of that step, writes result.json
# (status interrupted), and submitit requeues the job with the same overrides, at most
# max_num_timeout times for time-outs (preemptions do not count). The requeued job runs in the
# same sweep subdirectory and, with restart=auto, continues from that directory's latest
# checkpoint (metrics.csv rows after it are dropped, then appended; result.json counts the
# restarts). checkpoint_every also covers a job killed without the signal (node failure).
defaults:
  - override /hydra/launcher: submitit_slurm
restart: auto                # continue from the run directory's latest checkpoint, if any
output:
  checkpoint_every: 0.1      # [s] simulated time between checkpoints (+ at the signal, at the end)
hydra:
  launcher:
    timeout_min: 120        # [min]
    signal_delay_s: 120     # [s] the signal comes this long before the time limit
    max_num_timeout: 10     # [requeues] after time-outs (0 would end the job at the first)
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
