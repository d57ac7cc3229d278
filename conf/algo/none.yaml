# A controller that does not learn (no_vsl, rule): one iteration through the same collector,
# then the validation episodes; no gradient steps.
defaults:
  - controller_schema  # dvs_rg/config.py: this algorithm's own settings and their defaults
  - _self_
name: no_vsl  # or rule, mtfc (ControllerConfig)
