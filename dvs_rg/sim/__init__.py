"""The simulation: one libsumo session per process, reward terms and episode metrics."""
