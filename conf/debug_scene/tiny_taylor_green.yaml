# debug=tiny for scene=taylor_green (selected by config.yaml): 16 x 16 = 256 particles, 5 steps.
dx: 0.125             # [m]
t_end: 0.005          # [s]
