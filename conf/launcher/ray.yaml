# @package _global_
# Ray on this machine (pip install 'taichi_sph2[ray]'; optional, heavy). Loopback only.
defaults:
  - override /hydra/launcher: ray
hydra:
  launcher:
    ray:
      init:
        num_cpus: 2  # [cores]
        include_dashboard: false
        _node_ip_address: 127.0.0.1
runtime:
  cpu_max_num_threads: 1  # [threads per job]
