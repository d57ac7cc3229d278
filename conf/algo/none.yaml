# A controller that does not learn (no_vsl, rule): one iteration through the same collector,
# then the validation episodes; no gradient steps.
name: no_vsl
iterations: 1
