"""``python -m dvs_rg.paired``: (re)write an evaluation folder's paired comparison against a baseline.

The command's code is :mod:`dvs_rg.evaluation.paired`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.evaluation.paired", run_name="__main__", alter_sys=True)
