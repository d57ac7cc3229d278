"""``python -m dvs_rg.replay``: one episode of a policy, a run or a controller, interval by interval, or in sumo-gui.

The command's code is :mod:`dvs_rg.evaluation.replay`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.evaluation.replay", run_name="__main__", alter_sys=True)
