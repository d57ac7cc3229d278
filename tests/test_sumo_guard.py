"""A test module that starts SUMO must be listed in ``tests/conftest.py`` SUMO_MODULES (marked
``sumo``, left out by ``make test-fast``): ``make test`` refuses SUMO's entry points to any
other module's tests, so a missing entry fails there too, not only in ``make test-fast``."""

from __future__ import annotations

import pytest

import dvs_rg.core.binaries as binaries
from tests.conftest import SUMO_MODULES, StartsSumo


def test_this_module_is_not_listed():
    assert __name__.rpartition(".")[2] not in SUMO_MODULES


@pytest.mark.parametrize("entry", ["sumo_binary", "import_libsumo", "import_traci"])
def test_a_module_outside_sumo_modules_cannot_reach_sumo(entry):
    args = ("sumo",) if entry == "sumo_binary" else ()
    with pytest.raises(StartsSumo, match=r"SUMO_MODULES"):
        getattr(binaries, entry)(*args)
