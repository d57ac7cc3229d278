"""``python -m dvs_rg.doc_blocks``: keep the tables in the docs that copy committed result files equal to them.

The command's code is :mod:`dvs_rg.core.doc_blocks`; this module only runs it."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.core.doc_blocks", run_name="__main__", alter_sys=True)
