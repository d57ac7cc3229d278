"""A test that starts SUMO must be marked ``sumo`` (its module listed in ``tests/conftest.py``
SUMO_MODULES, or the test marked itself), which ``make test-fast`` leaves out: ``make test``
refuses SUMO's entry points to every other test, so a missing mark fails there too."""

from __future__ import annotations

import pytest

import dvs_rg.core.binaries as binaries
from tests.conftest import SUMO_MODULES, StartsSumo


def test_this_module_is_not_listed():
    assert __name__.rpartition(".")[2] not in SUMO_MODULES


@pytest.mark.parametrize("entry", ["sumo_binary", "import_libsumo", "import_traci"])
def test_a_test_not_marked_sumo_cannot_reach_sumo(entry):
    args = ("sumo",) if entry == "sumo_binary" else ()
    with pytest.raises(StartsSumo, match=r"test_sumo_guard.py::test_a_test_not_marked_sumo.* mark it sumo"):
        getattr(binaries, entry)(*args)


@pytest.mark.sumo
def test_a_test_marked_sumo_reaches_sumo():
    assert binaries.sumo_binary("sumo").endswith("sumo") and binaries.import_libsumo().__name__ == "libsumo"
