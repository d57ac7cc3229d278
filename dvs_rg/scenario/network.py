"""Build a scenario's ``.net.xml`` from its plain-XML sources with netconvert (cached), or
take a road's finished ``.net.xml`` as it is (copied into the cache, keyed by its content)."""

from __future__ import annotations

import functools
import subprocess
from pathlib import Path

from dvs_rg.core.binaries import sumo_binary
from dvs_rg.core.files import atomic_path, cache_dir, content_hash
from dvs_rg.scenario.spec import ScenarioSpec

NETCONVERT_OPTIONS = ("--no-turnarounds", "true", "--offset.disable-normalization", "true")


def network_hash(spec: ScenarioSpec) -> str:
    """Hash of everything the network depends on: sources, options, netconvert's version (a
    finished network: its bytes alone)."""
    if "net" in spec.files:
        return content_hash([spec.source("net"), "net-v1"])
    sources = [spec.source(k) for k in ("nodes", "edges", "connections", "types")]
    return content_hash([*sources, " ".join(NETCONVERT_OPTIONS), _netconvert_version()])


def build_network(spec: ScenarioSpec, out: Path | None = None) -> Path:
    """Path of the built network; netconvert runs only when its sources changed.

    With ``out`` the network is written there (from the cache), else it stays in the cache.
    """
    cached = cache_dir() / "networks" / network_hash(spec) / f"{spec.name}.net.xml"
    if not cached.exists():
        with atomic_path(cached) as tmp:
            if "net" in spec.files:
                tmp.write_bytes(spec.source("net").read_bytes())
            else:
                _netconvert(spec, tmp)
    if out is None:
        return cached
    with atomic_path(Path(out)) as tmp:
        tmp.write_bytes(cached.read_bytes())
    return Path(out)


def _netconvert(spec: ScenarioSpec, output: Path) -> None:
    cmd = [
        sumo_binary("netconvert"),
        "--node-files", str(spec.source("nodes")),
        "--edge-files", str(spec.source("edges")),
        "--connection-files", str(spec.source("connections")),
        "--type-files", str(spec.source("types")),
        *NETCONVERT_OPTIONS,
        "--output-file", str(output),
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"netconvert failed on {spec.source_dir}:\n{proc.stdout}{proc.stderr}")


@functools.cache
def _netconvert_version() -> str:
    """netconvert's version line, asked once per process (the wheel's binary does not change)."""
    proc = subprocess.run([sumo_binary("netconvert"), "--version"], capture_output=True, text=True)
    return proc.stdout.splitlines()[0] if proc.stdout else ""
