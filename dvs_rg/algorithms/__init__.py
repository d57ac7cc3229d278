"""Learning algorithms behind one small surface: build from config, collect, update."""
