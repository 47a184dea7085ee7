# debug=tiny for scene=abc_flow_kinematic (selected by config.yaml): 8^3 = 512 particles, 5 steps.
dx: 0.25              # [m]
t_end: 0.005          # [s]
