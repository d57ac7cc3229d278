"""A training run: the command and its checks, the loop, collection and collectors, validation and best.pt, resume rules, run folders, loggers, checkpoints, the shareable policy file."""
