"""``python -m dvs_rg.replay``: replay one episode of a policy, a run or a baseline, interval by interval; watch it in sumo-gui (:mod:`dvs_rg.evaluation.replay`)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.evaluation.replay", run_name="__main__", alter_sys=True)
