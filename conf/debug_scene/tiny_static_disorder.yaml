# debug=tiny for scene=static_disorder (selected by config.yaml): 12 x 12 = 144 particles.
n: 12                 # [particles per axis]
