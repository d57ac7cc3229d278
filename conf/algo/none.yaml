# No-VSL (a controller that does not learn, with no settings): one iteration through the same collector,
# then the validation episodes; no gradient steps.
defaults:
  - controller_schema  # dvs_rg/config/schemas.py: this algorithm's own settings and their defaults
  - _self_
name: no_vsl
