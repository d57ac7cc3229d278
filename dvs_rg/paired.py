"""``python -m dvs_rg.paired``: paired comparison against a baseline on common demand seeds (:mod:`dvs_rg.evaluation.paired`)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.evaluation.paired", run_name="__main__", alter_sys=True)
