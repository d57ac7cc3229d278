# DVS-PPO: an MLP on the flat observation; otherwise graph.yaml's (ModelConfig's) settings.
state: flat
