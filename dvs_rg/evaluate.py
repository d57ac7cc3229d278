"""``python -m dvs_rg.evaluate``: trained runs, policy files and the controllers that do not learn on the same held-out demand seeds.

The command's code is :mod:`dvs_rg.evaluation.evaluate`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.evaluation.evaluate", run_name="__main__", alter_sys=True)
