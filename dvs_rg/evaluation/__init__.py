"""Held-out comparisons: what each method is, the episode tables and paired CIs, figures, evaluate, replay and the GUI, the state's value, the result verifier."""
