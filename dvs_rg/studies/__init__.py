"""Studies over many episodes: the box search, the headroom study and its summary, the Optuna tuner."""
