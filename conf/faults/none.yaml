# No sensor faults.
kind: null
rate: 0.0
