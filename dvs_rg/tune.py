"""``python -m dvs_rg.tune``: tune a training config on the validation seeds: ``python -m dvs_rg.tune SPACE [OVERRIDE...]``.

The command's code is :mod:`dvs_rg.studies.tune`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.studies.tune", run_name="__main__", alter_sys=True)
