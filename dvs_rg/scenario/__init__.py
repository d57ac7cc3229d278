"""The road: network built from XML sources, demand per seed, lane layout and graph."""
