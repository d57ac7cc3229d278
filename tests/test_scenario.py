"""The built network against docs/SCENARIO.md: lanes, lengths, speeds, connections; the CLI."""

from __future__ import annotations

import subprocess

import pytest
import sumolib

from dvs_rg.core.binaries import sumo_binary
from dvs_rg.scenario.__main__ import main as scenario_main
from dvs_rg.scenario.network import build_network
from dvs_rg.scenario.road import get_scenario

MERGE = get_scenario("merge")

# edge: (lanes, length m) from docs/SCENARIO.md's geometry table
GEOMETRY = {
    "m2": (5, 45.8), "m3": (5, 200.3), "m4": (5, 196.9), "m5": (5, 201.3), "m6": (5, 201.5),
    "m7": (6, 128.9), "m8": (5, 200.1), "m9": (5, 201.7), "rin2": (1, 341.9), "rin3": (1, 196.6),
    "rout1": (1, 201.3), "rout2": (1, 106.3),
}  # fmt: skip


def _expected_connections() -> set[tuple[str, str]]:
    """docs/SCENARIO.md's lane connections, written out lane by lane."""
    conns = {("rin3_0", "m7_0"), ("m7_0", "rout1_0"), ("m7_1", "rout1_0")}
    conns |= {(f"m6_{i}", f"m7_{i + 1}") for i in range(5)}
    conns |= {(f"m7_{i}", f"m8_{i - 1}") for i in range(1, 6)}
    for a, b in [("m2", "m3"), ("m3", "m4"), ("m4", "m5"), ("m5", "m6"), ("m8", "m9")]:
        conns |= {(f"{a}_{i}", f"{b}_{i}") for i in range(5)}
    conns |= {("rin2_0", "rin3_0"), ("rout1_0", "rout2_0")}
    return conns


@pytest.fixture(scope="module")
def net(net_file):
    return sumolib.net.readNet(str(net_file), withInternal=False)


def test_edges_have_the_scenarios_lanes_lengths_and_limit(net):
    assert {e.getID() for e in net.getEdges()} == set(GEOMETRY)
    for edge_id, (lanes, length) in GEOMETRY.items():
        edge = net.getEdge(edge_id)
        assert edge.getLaneNumber() == lanes, edge_id
        for lane in edge.getLanes():
            assert lane.getLength() == pytest.approx(length, abs=0.01), lane.getID()
            assert lane.getSpeed() == pytest.approx(33.33), lane.getID()
    assert net.getEdge("rin3").getType() == "motorway_link"


def test_lane_connections_are_exactly_the_scenarios(net):
    found = {
        (lane.getID(), c.getToLane().getID())
        for edge in net.getEdges()
        for lane in edge.getLanes()
        for c in lane.getOutgoing()
    }
    assert found == _expected_connections()


def test_network_is_cached_by_source_hash(net_file):
    mtime = net_file.stat().st_mtime_ns
    assert build_network(MERGE) == net_file
    assert net_file.stat().st_mtime_ns == mtime


def test_cli_writes_a_scenario_that_sumo_runs(tmp_path, capsys):
    assert scenario_main(["build", "--seed", "3", "--out", str(tmp_path)]) == 0
    for name in ("merge.net.xml", "merge.rou.xml", "merge.sumocfg"):
        assert (tmp_path / name).stat().st_size > 0
    proc = subprocess.run(
        [sumo_binary("sumo"), "-c", "merge.sumocfg", "--end", "120", "--no-step-log", "true",
         "--duration-log.statistics", "true"],
        cwd=tmp_path, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "Inserted:" in proc.stdout


def test_cli_rejects_an_unknown_scenario(tmp_path, capsys):
    with pytest.raises(SystemExit):
        scenario_main(["build", "--scenario", "ring", "--out", str(tmp_path)])
    assert "scenario='ring' is not allowed" in capsys.readouterr().err
