"""``python -m dvs_rg.state_value``: what reading the state is worth to a policy: the policy minus its constant projection.

The command's code is :mod:`dvs_rg.evaluation.state_value`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.evaluation.state_value", run_name="__main__", alter_sys=True)
