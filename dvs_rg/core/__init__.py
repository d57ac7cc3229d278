"""Infrastructure that knows nothing of traffic or learning: errors, atomic files, stopping, provenance, the task runner (processes or Ray), the cache folder, the SUMO binaries. No torch."""
