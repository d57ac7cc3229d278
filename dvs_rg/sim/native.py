"""The per-second readings in compiled code: ``readings.cpp``, built once and cached.

Every simulated second the session reads the lanes, counts TTC conflicts and sums the
halting vehicles. In Python these readings cost about a fifth of SUMO's own step time
(``timing/readings_over_sumo``); the compiled pass makes the same libsumo calls from C++,
inside the libsumo module already loaded, and gives identical episodes
(``tests/test_native.py``).

``DVS_RG_READINGS`` picks the pass: ``auto`` (the default) builds it with ``$CXX`` (else
``c++``) against the eclipse-sumo wheel's libsumo headers on first use, caches the library
under the cache folder (``native/``), and falls back to Python, with one warning, when it
cannot be built; ``native`` makes a failed build an error; ``python`` never builds.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import warnings
from collections.abc import Sequence
from functools import cache
from importlib import metadata
from pathlib import Path

import numpy as np

from dvs_rg.core.files import atomic_path, cache_dir, content_hash

SOURCE = Path(__file__).with_name("readings.cpp")
MODES = ("auto", "native", "python")
#: Flags that keep every double operation as written (no fused multiply-add), as Python does.
FLAGS = ("-O2", "-std=c++17", "-shared", "-fPIC", "-ffp-contract=off")


class NativeBuildError(RuntimeError):
    """The compiled readings could not be built or loaded."""


def mode(value: str | None = None) -> str:
    """``value``, else ``DVS_RG_READINGS`` (default ``auto``), checked."""
    name = "readings"
    if value is None:
        name, value = "DVS_RG_READINGS", os.environ.get("DVS_RG_READINGS", "auto")
    if value not in MODES:
        raise ValueError(f"{name}={value!r}: expected one of {', '.join(MODES)}")
    return value


def _libsumo_paths() -> tuple[Path, Path]:
    """The loaded libsumo module's shared object and the matching C++ headers."""
    import libsumo._libsumo as compiled

    versions = {name: _version(name) for name in ("libsumo", "eclipse-sumo")}
    if len(set(versions.values())) != 1:
        raise NativeBuildError(f"the libsumo headers must match libsumo: versions {versions}")
    try:
        import sumo  # the eclipse-sumo wheel, which ships libsumo's headers
    except ImportError as exc:
        raise NativeBuildError(f"the eclipse-sumo wheel (libsumo's headers) is missing: {exc}") from exc
    include = Path(sumo.SUMO_HOME) / "include"
    if not (include / "libsumo" / "libsumo.h").exists():
        raise NativeBuildError(f"no libsumo headers under {include}")
    return Path(compiled.__file__).resolve(), include


def _version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "absent"


@cache
def library_path() -> Path:
    """The built library, compiled on first use for this libsumo and this source."""
    shared_object, include = _libsumo_paths()
    compiler = os.environ.get("CXX", "c++")
    if shutil.which(compiler) is None:
        raise NativeBuildError(f"no C++ compiler {compiler!r} on PATH (set CXX)")
    key = content_hash([SOURCE, str(shared_object), _version("libsumo"), compiler, *FLAGS])
    target = cache_dir() / "native" / key / "readings.so"
    if target.exists():
        return target
    with atomic_path(target, suffix=".so") as tmp:
        cmd = [compiler, *FLAGS, "-I", str(include), str(SOURCE), "-o", str(tmp), str(shared_object),
               f"-Wl,-rpath,{shared_object.parent}"]  # fmt: skip
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise NativeBuildError(f"building {SOURCE.name} failed ({' '.join(cmd)}):\n{proc.stderr[-2000:]}")
    return target


@cache
def _load() -> ctypes.CDLL:
    lib = ctypes.CDLL(str(library_path()))
    strings, pointer = ctypes.POINTER(ctypes.c_char_p), ctypes.c_void_p  # arrays as numpy addresses
    lib.dvs_readings_new.argtypes = [
        strings,
        ctypes.c_int,
        strings,
        ctypes.c_int,
        ctypes.c_double,
        ctypes.c_double,
    ]
    lib.dvs_readings_new.restype = pointer
    lib.dvs_readings_free.argtypes = [pointer]
    lib.dvs_readings_error.argtypes = [pointer]
    lib.dvs_readings_error.restype = ctypes.c_char_p
    lib.dvs_readings_lanes.argtypes = [pointer] * 3
    lib.dvs_readings_second.argtypes = [pointer] * 4
    return lib


class NativeReadings:
    """The compiled readings of one scenario: ``lanes`` in state order, ``edges`` for the
    halting count. The arrays returned are overwritten by the next call."""

    def __init__(
        self, lanes: Sequence[str], edges: Sequence[str], threshold: float, lookahead: float
    ) -> None:
        self._lib = _load()
        lane_names = (ctypes.c_char_p * len(lanes))(*[name.encode() for name in lanes])
        edge_names = (ctypes.c_char_p * len(edges))(*[name.encode() for name in edges])
        self._handle = self._lib.dvs_readings_new(
            lane_names, len(lanes), edge_names, len(edges), threshold, lookahead
        )
        self.occupancy = np.zeros(len(lanes))
        self.speed = np.zeros(len(lanes))
        self._counts = np.zeros(3, dtype=np.int64)
        self._pointers = [ctypes.c_void_p(a.ctypes.data) for a in (self.occupancy, self.speed, self._counts)]

    def lanes(self) -> tuple[np.ndarray, np.ndarray]:
        """Lane occupancy (%) and mean speed (m/s) of the last step."""
        occupancy, speed, _ = self._pointers
        self._check(self._lib.dvs_readings_lanes(self._handle, occupancy, speed))
        return self.occupancy, self.speed

    def second(self) -> tuple[np.ndarray, np.ndarray, int, int, int]:
        """The lane readings, the vehicles on the state lanes, their TTC conflicts and the
        halting vehicles of the whole network, of the last step."""
        self._check(self._lib.dvs_readings_second(self._handle, *self._pointers))
        vehicles, conflicts, halting = self._counts.tolist()
        return self.occupancy, self.speed, vehicles, conflicts, halting

    def _check(self, status: int) -> None:
        if status:
            raise RuntimeError(
                f"the compiled readings failed: {self._lib.dvs_readings_error(self._handle).decode()}"
            )

    def __del__(self) -> None:
        handle, self._handle = getattr(self, "_handle", None), None
        if handle:
            self._lib.dvs_readings_free(handle)


def native_readings(
    lanes: Sequence[str],
    edges: Sequence[str],
    threshold: float,
    lookahead: float,
    readings: str | None = None,
) -> NativeReadings | None:
    """A :class:`NativeReadings`, or None for the Python pass (``readings``, else
    ``DVS_RG_READINGS``: see the module)."""
    chosen = mode(readings)
    if chosen == "python":
        return None
    try:
        return NativeReadings(lanes, edges, threshold, lookahead)
    except (NativeBuildError, OSError) as exc:
        if chosen == "native":
            raise NativeBuildError(f"the compiled readings were asked for (readings=native): {exc}") from exc
        _warn_once(str(exc))
        return None


@cache
def _warn_once(reason: str) -> None:
    warnings.warn(
        f"the compiled per-second readings are unavailable, using Python (slower, same results): {reason}",
        RuntimeWarning,
        stacklevel=3,
    )
