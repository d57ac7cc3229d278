"""``python -m dvs_rg.archive``: keep finished training runs small enough to commit: ``python -m dvs_rg.archive FOLDER...``.

The command's code is :mod:`dvs_rg.training.archive`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.training.archive", run_name="__main__", alter_sys=True)
