"""``python -m dvs_rg.evaluate``: evaluate trained runs and no control on the same held-out demand seeds (:mod:`dvs_rg.evaluation.evaluate`)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.evaluation.evaluate", run_name="__main__", alter_sys=True)
