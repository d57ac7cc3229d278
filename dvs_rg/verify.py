"""``python -m dvs_rg.verify``: do the committed results still come out the same? Rerun a sample of their episodes.

The command's code is :mod:`dvs_rg.evaluation.verify`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.evaluation.verify", run_name="__main__", alter_sys=True)
