"""``python -m dvs_rg.headroom``: how much can any controller gain on a scenario? Open-loop plans and feedback, searched.

The command's code is :mod:`dvs_rg.studies.headroom`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.studies.headroom", run_name="__main__", alter_sys=True)
