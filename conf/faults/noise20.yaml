# Every reading carries multiplicative Gaussian noise (std 20 %).
kind: noise
rate: 1.0
noise_std: 0.2
