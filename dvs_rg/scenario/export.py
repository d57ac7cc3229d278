"""Write a scenario to a folder that ``sumo -c`` and ``sumo-gui -c`` run as it is."""

from __future__ import annotations

from pathlib import Path

from dvs_rg.core.files import atomic_write_text
from dvs_rg.scenario.demand import build_demand
from dvs_rg.scenario.network import build_network
from dvs_rg.scenario.spec import ScenarioSpec

SUMOCFG = """<?xml version="1.0" encoding="UTF-8"?>
<configuration>
    <input>
        <net-file value="{name}.net.xml"/>
        <route-files value="{name}.rou.xml"/>
    </input>
    <time>
        <begin value="{begin}"/>
        <end value="{end}"/>
        <step-length value="1"/>
    </time>
    <random_number>
        <seed value="{seed}"/>
    </random_number>
</configuration>
"""


def write_scenario(
    spec: ScenarioSpec, seed: int, out: Path, begin: int = 0, end: int | None = None
) -> dict[str, Path]:
    """Write ``{name}.net.xml``, ``{name}.rou.xml`` (demand ``seed``) and ``{name}.sumocfg``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    end = spec.hours * 3600 if end is None else end
    paths = {
        "net": build_network(spec, out / f"{spec.name}.net.xml"),
        "routes": build_demand(spec, seed, out / f"{spec.name}.rou.xml"),
        "config": out / f"{spec.name}.sumocfg",
    }
    atomic_write_text(paths["config"], SUMOCFG.format(name=spec.name, begin=begin, end=end, seed=seed))
    return paths
