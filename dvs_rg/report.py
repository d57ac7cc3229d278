"""``python -m dvs_rg.report``: learning curves and held-out results of training runs: ``python -m dvs_rg.report DIR...``.

The command's code is :mod:`dvs_rg.evaluation.report`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.evaluation.report", run_name="__main__", alter_sys=True)
