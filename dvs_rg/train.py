"""``python -m dvs_rg.train``: train a controller: ``python -m dvs_rg.train +experiment=rg`` (Hydra) (:mod:`dvs_rg.training.train`)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.training.train", run_name="__main__", alter_sys=True)
