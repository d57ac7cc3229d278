# The switching feedback reference: a plan while the watched lanes' reading crosses a
# threshold, v_max otherwise, with hysteresis and a minimum hold (SwitchSchema;
# dvs_rg/algorithms/switch.py documents it): algo.on=0.08 algo.plan=[24.1,14.8,13.6,15.7].
defaults:
  - switch_schema  # dvs_rg/config/controller_settings.py: its settings and their defaults
  - _self_
name: switch
