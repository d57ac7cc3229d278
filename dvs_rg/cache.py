"""``python -m dvs_rg.cache``: what the cache holds, and emptying it: ``python -m dvs_rg.cache show|clear [PART ...]``.

The command's code is :mod:`dvs_rg.core.cache`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.core.cache", run_name="__main__", alter_sys=True)
