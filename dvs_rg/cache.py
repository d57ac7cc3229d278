"""``python -m dvs_rg.cache``: ``python -m dvs_rg.cache show|clear [PART ...]``: what the cache holds, and emptying it (:mod:`dvs_rg.core.cache`)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.core.cache", run_name="__main__", alter_sys=True)
