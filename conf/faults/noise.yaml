# Gaussian noise on perceived block positions, drawn afresh each cycle; the world is unchanged.
kind: noise
noise_std: 0.001   # [m]
noise_z: false
