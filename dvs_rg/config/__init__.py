"""What a run is, as data: the Hydra schemas (the one home of every default), the algorithm and controller settings, the metric registry, the seed splits, the presets and group files. No torch."""
