"""``python -m dvs_rg.doc_blocks``: tables in the docs that are copies of committed result files, kept equal to them (:mod:`dvs_rg.core.doc_blocks`)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("dvs_rg.core.doc_blocks", run_name="__main__", alter_sys=True)
