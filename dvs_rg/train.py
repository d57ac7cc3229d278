"""``python -m dvs_rg.train``: train a controller (Hydra): ``python -m dvs_rg.train +experiment=rg``.

The command's code is :mod:`dvs_rg.training.train`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.training.train", run_name="__main__", alter_sys=True)
