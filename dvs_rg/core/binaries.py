"""Locate SUMO's binaries and libsumo, with an error that says what to install."""

from __future__ import annotations

import shutil
from pathlib import Path

from dvs_rg.core.errors import SumoNotFoundError

_INSTALL = "pip install 'eclipse-sumo==1.28.*' 'libsumo==1.28.*' 'sumolib==1.28.*'"


def sumo_binary(name: str) -> str:
    """Path of the SUMO tool ``name`` (``sumo``, ``netconvert``, ...).

    The eclipse-sumo wheel is preferred; a ``sumo`` on PATH is the fallback.
    """
    try:
        import sumo  # the eclipse-sumo wheel

        candidate = Path(sumo.SUMO_HOME) / "bin" / name
        if candidate.exists():
            return str(candidate)
    except ImportError:
        pass
    found = shutil.which(name)
    if found is None:
        raise SumoNotFoundError(
            f"the SUMO binary {name!r} was not found: install the eclipse-sumo package ({_INSTALL})"
        )
    return found


def import_libsumo():
    """The libsumo module, or an error naming the package to install."""
    try:
        import libsumo
    except ImportError as exc:
        raise SumoNotFoundError(
            f"libsumo could not be imported ({exc}): install the libsumo package ({_INSTALL})"
        ) from exc
    return libsumo


def import_traci():
    """The TraCI module (it drives ``sumo-gui``, which libsumo cannot), or an error naming the
    package to install. Its ``getLeader`` answers ``("", -1)`` without a leader, as libsumo's."""
    try:
        import traci
    except ImportError as exc:
        raise SumoNotFoundError(
            f"traci could not be imported ({exc}): install the traci package (pip install 'traci==1.28.*')"
        ) from exc
    traci.setLegacyGetLeader(False)
    return traci


def compiled_getter(lib, domain: str, name: str):
    """libsumo's compiled getter behind ``lib.<domain>.<name>``, skipping its Python wrapper.

    The wrappers only forward their argument; calling the compiled function directly saves
    about 0.4 µs a call, which is most of the per-vehicle cost. Falls back to the wrapper.
    """
    return getattr(getattr(lib, "_libsumo", None), f"{domain}_{name}", None) or getattr(
        getattr(lib, domain), name
    )
