"""Road files (issue 37): the shipped roads read from theirs give the scenarios, networks and
demand files they gave as Python code, byte for byte; a road made here, outside the
repository, trains; and every bad road is refused with one line before SUMO starts."""

from __future__ import annotations

import hashlib
import json
import re
import shutil
from pathlib import Path

import pytest
import yaml

from dvs_rg.core.errors import ConfigError
from dvs_rg.scenario.demand import build_demand
from dvs_rg.scenario.network import build_network, network_hash
from dvs_rg.scenario.road import RoadError, get_scenario, load_road
from dvs_rg.scenario.spec import SUMO_SOURCES
from dvs_rg.sim.config import SimConfig

#: What the shipped scenarios were as Python code (dvs_rg/scenario/spec.py before the road
#: files), ``<sumo>`` for the sources folder; their network hash, the SHA-256 (first 16 hex
#: digits) of the built network after netconvert's header (which holds the date and the
#: paths) and of the seed-20001 route file, and the route file's cache folder.
SHIPPED = {
    "merge": (
        "ScenarioSpec(name='merge', source_dir=PosixPath('<sumo>/merge'), areas={'MI': ('m4',), 'DSA': ('m5',), "
        "'AA': ('m6',), 'RI': ('rin3',), 'MA': ('m7',)}, controlled_area='DSA', merge_area='MA', "
        "throughput_edges=('m8', 'rout1'), origins=(Origin(name='mainline', hourly_volumes=(3999, 7236, 6429, "
        "6702, 6406), routes=(Route(name='M2M', edges=('m2', 'm3', 'm4', 'm5', 'm6', 'm7', 'm8', 'm9'), "
        "share=0.75), Route(name='M2Off', edges=('m2', 'm3', 'm4', 'm5', 'm6', 'm7', 'rout1', 'rout2'), "
        "share=0.25))), Origin(name='onramp', hourly_volumes=(480, 1153, 1129, 1176, 1095), "
        "routes=(Route(name='On2M', edges=('rin2', 'rin3', 'm7', 'm8', 'm9'), share=1.0),))), "
        "vehicle_type='mix', onramp_origin='onramp', offramp_route='M2Off', heavy_types=('type1', 'type2'), "
        "heavy_share=None, driver='paper', road_speed_limit=33.33, files={'nodes': 'merge.nod.xml', "
        "'edges': 'merge.edg.xml', 'connections': 'merge.con.xml', 'types': 'merge.typ.xml', "
        "'vtypes': 'merge.vtypes.xml'})",
        "91ccfb8903972e23", "7c5ee4a13e03fc55", "ec1f30063c9f5124", "3d93c452d0c80157",
    ),
    "lanedrop": (
        "ScenarioSpec(name='lanedrop', source_dir=PosixPath('<sumo>/lanedrop'), areas={'MI': ('m4',), "
        "'DSA': ('m5',), 'AA': ('m6',), 'MA': ('m7',)}, controlled_area='DSA', merge_area='MA', "
        "throughput_edges=('m8',), origins=(Origin(name='mainline', hourly_volumes=(3600, 6300, 5900, 6100, "
        "5800), routes=(Route(name='M2M', edges=('m2', 'm3', 'm4', 'm5', 'm6', 'm7', 'm8', 'm9'), "
        "share=1.0),)),), vehicle_type='mix', onramp_origin=None, offramp_route=None, "
        "heavy_types=('type1', 'type2'), heavy_share=None, driver='paper', road_speed_limit=33.33, "
        "files={'nodes': 'lanedrop.nod.xml', 'edges': 'lanedrop.edg.xml', 'connections': "
        "'lanedrop.con.xml', 'types': 'lanedrop.typ.xml', 'vtypes': '../merge/merge.vtypes.xml'})",
        "b1137f7919f49e45", "a272c297c21aa051", "132579482058d3f0", "a6ef91b054a83fb5",
    ),
}  # fmt: skip


def _sha(path: Path, after: bytes = b"") -> str:
    data = path.read_bytes()
    return hashlib.sha256(data[data.index(after) :]).hexdigest()[:16]


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_road_gives_the_scenario_network_and_demand_it_gave_as_code(name):
    text, net_hash, net_sha, demand_sha, demand_key = SHIPPED[name]
    spec = get_scenario(name)
    assert repr(spec).replace(str(SUMO_SOURCES), "<sumo>") == text
    assert network_hash(spec) == net_hash and _sha(build_network(spec), b"<net ") == net_sha
    route_file = build_demand(spec, 20001)
    assert route_file.parent.name == demand_key and _sha(route_file) == demand_sha


#: A road of its own, made here from lanedrop's sources: 3 lanes of which the leftmost ends.
ROAD = {
    "name": "mine",
    "network": {"nodes": "n.nod.xml", "edges": "n.edg.xml", "connections": "n.con.xml", "types": "n.typ.xml"},
    "vehicle_types": "v.xml",
    "heavy_types": ["type1", "type2"],
    "areas": {"UP": ["m4"], "CTRL": ["m5"], "ACC": ["m6"], "DROP": ["m7"]},
    "controlled_area": "CTRL",
    "bottleneck_area": "DROP",
    "throughput_edges": ["m8"],
    "demand": {
        "origins": [
            {
                "name": "main",
                "hourly_volumes": [3000, 5200],
                "routes": [{"name": "through", "edges": ["m2", "m3", "m4", "m5", "m6", "m7", "m8", "m9"], "share": 1.0}],
            }
        ]
    },
}


#: Its edges: lanedrop's chain with three lanes that narrow to two after m7.
EDGES = "<edges>\n" + "".join(
    f'    <edge id="{e}" from="{a}" to="{b}" type="motorway" numLanes="{n}" length="{length}"/>\n'
    for e, a, b, n, length in [("m2", "B", "C", 3, 100.0), ("m3", "C", "D", 3, 300.0), ("m4", "D", "E", 3, 200.0),
                               ("m5", "E", "F", 3, 200.0), ("m6", "F", "G", 3, 200.0), ("m7", "G", "H", 3, 200.0),
                               ("m8", "H", "I", 2, 200.0), ("m9", "I", "J", 2, 300.0)]
) + "</edges>\n"  # fmt: skip
CONNECTIONS = (
    '<connections>\n    <connection from="m7" to="m8" fromLane="0" toLane="0"/>\n'
    '    <connection from="m7" to="m8" fromLane="1" toLane="1"/>\n</connections>\n'
)


def write_road(folder: Path, road: dict | None = None) -> Path:
    """A road file and its sources in ``folder`` (outside the repository)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "n.edg.xml").write_text(EDGES)
    (folder / "n.con.xml").write_text(CONNECTIONS)
    shutil.copy(SUMO_SOURCES / "lanedrop" / "lanedrop.nod.xml", folder / "n.nod.xml")
    shutil.copy(SUMO_SOURCES / "lanedrop" / "lanedrop.typ.xml", folder / "n.typ.xml")
    shutil.copy(SUMO_SOURCES / "merge" / "merge.vtypes.xml", folder / "v.xml")
    path = folder / "road.yaml"
    path.write_text(yaml.safe_dump(road if road is not None else ROAD, sort_keys=False))
    return path


def test_a_road_of_ones_own_reads_its_lanes_from_its_network(tmp_path):
    from dvs_rg.sim.layouts import scenario_layout

    path = write_road(tmp_path / "road")
    spec = load_road(path)
    assert spec.name == "mine" and list(spec.areas) == ["UP", "CTRL", "ACC", "DROP"]
    layout = scenario_layout(SimConfig(scenario=str(path), window_begin=3000, window_end=3120))
    assert layout.controlled_lanes == ("m5_0", "m5_1", "m5_2")
    assert len(layout.edge_lanes["m8"]) == 2


def _edit(**changes) -> dict:
    road = json.loads(json.dumps(ROAD))
    for dotted, value in changes.items():
        node, *path = dotted.split("__")
        target = road
        keys = [node, *path]
        for key in keys[:-1]:
            target = target[int(key)] if isinstance(target, list) else target[key]
        last = keys[-1]
        if value is _DROP:
            del target[last]
        elif isinstance(target, list):
            target[int(last)] = value
        else:
            target[last] = value
    return road


_DROP = object()
_ROUTE = "demand__origins__0__routes__0__edges"

BAD_ROADS = {
    "an unknown edge": (_edit(areas__CTRL=["m5x"]), r"areas\.CTRL=\['m5x'\] is not allowed: edges of the network \(it has no edge 'm5x'"),
    "an area with no lanes": (_edit(areas__ACC=[]), r"areas\.ACC=\[\] is not allowed: edges with at least one lane"),
    "a route that is not connected": (_edit(**{_ROUTE: ["m2", "m3", "m5", "m6", "m7", "m8", "m9"]}),
                                      r"routes\[0\]\.edges=.* is not allowed: a connected route \(edge 'm3' does not lead to 'm5'\)"),
    "a controlled area downstream of the bottleneck": (_edit(controlled_area="DROP", bottleneck_area="ACC"),
                                                       r"controlled_area='DROP' is not allowed: an area upstream of the bottleneck 'ACC'"),
    "a missing file": (_edit(network__types="nowhere.typ.xml"), r"network\.types='nowhere\.typ\.xml' is not allowed: an existing file"),
    "an unknown key": (_edit(lanes=3), r"lanes=3 is not allowed: one of the road keys"),
}  # fmt: skip


@pytest.mark.parametrize("case", BAD_ROADS)
def test_a_bad_road_is_refused_with_one_line_naming_the_file_and_the_key(case, tmp_path, monkeypatch):
    import dvs_rg.core.binaries as binaries

    road, pattern = BAD_ROADS[case]
    path = write_road(tmp_path / "road", road)
    monkeypatch.setattr(binaries, "sumo_binary", lambda *a: pytest.fail("a SUMO tool started"))
    with pytest.raises(RoadError) as err:
        SimConfig(scenario=str(path), window_begin=3000, window_end=3120)
    message = str(err.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    assert re.search(pattern, message), message


def test_demand_that_does_not_reach_the_window_is_refused_by_name(tmp_path):
    path = write_road(tmp_path / "road")  # two hours of demand
    with pytest.raises(ConfigError, match=rf"window_end=9000 is not allowed: .*ends at 7200 s \({path}\)"):
        SimConfig(scenario=str(path), window_begin=3000, window_end=9000)


def test_an_unknown_scenario_name_says_what_is_allowed():
    with pytest.raises(ConfigError, match=r"scenario='lanedorp' is not allowed: a shipped road \['lanedrop', 'merge'\]"):
        SimConfig(scenario="lanedorp")


def guide_road(folder: Path) -> Path:
    """The worked example of docs/guide/roads.md, its files as the page gives them."""
    page = (Path(__file__).resolve().parents[1] / "docs" / "guide" / "roads.md").read_text()
    blocks = re.findall(r"<!-- file: (\S+) -->\n```\w+\n(.*?)```", page, re.S)
    assert {name for name, _ in blocks} == {"ramp.nod.xml", "ramp.typ.xml", "ramp.edg.xml", "ramp.con.xml", "road.yaml"}
    folder.mkdir(parents=True)
    for name, text in blocks:
        (folder / name).write_text(text)
    shutil.copy(SUMO_SOURCES / "merge" / "merge.vtypes.xml", folder / "vtypes.xml")  # as the page says
    return folder / "road.yaml"


def _policy_on_other_roads(tmp_path: Path, policy: str, capsys) -> None:
    """replay --road: the same road moved is let through, another is refused with both named
    unless --any-road, and one with another lane count is refused even then."""
    from dvs_rg.evaluation import replay

    # the same road, moved: its name and network are the same, so it is let through
    moved = guide_road(tmp_path / "moved")
    assert replay.resolve(policy, str(moved))[3].sim.scenario == str(moved)

    # a road with other lane lengths: refused, both named; --any-road lets it run
    other = guide_road(tmp_path / "other")
    (other.parent / "ramp.nod.xml").write_text((other.parent / "ramp.nod.xml").read_text().replace('x="700"', 'x="760"'))
    data = yaml.safe_load(other.read_text())
    data["name"] = "ramp_drop_long"
    other.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(SystemExit):
        replay.main([policy, "--seed", "20001", "--road", str(other)])
    err = capsys.readouterr().err
    assert "was trained on scenario 'ramp_drop' (14 state lanes, 3 controlled" in err and "'ramp_drop_long'" in err
    out = replay.main([policy, "--seed", "20001", "--road", str(other), "--any-road", "--window-end", "3120", "--no-progress"])
    assert len(out["rows"]) == 4 and all(len(r["limits"]) == 3 for r in out["rows"])

    # a road with another lane count cannot run it even on purpose
    with pytest.raises(SystemExit):
        replay.main([policy, "--seed", "20001", "--road", "lanedrop", "--any-road"])
    assert "only on a road with as many state lanes" in capsys.readouterr().err


def test_the_guides_road_builds_trains_evaluates_replays_and_runs_a_headroom_search(tmp_path, capsys):
    """The guide's worked example, every command of it in one process, on short windows: a
    road that the package does not ship, with no change to the package; then its policy on
    other roads."""
    from hydra import compose, initialize_config_dir

    from dvs_rg.config.schemas import register_configs
    from dvs_rg.evaluation import evaluate, replay
    from dvs_rg.scenario.__main__ import main as scenario_main
    from dvs_rg.studies import headroom
    from dvs_rg.training.train import run

    road = guide_road(tmp_path / "myroad")
    assert scenario_main(["build", "--scenario", str(road), "--seed", "0", "--out", str(tmp_path / "build")]) == 0
    assert (tmp_path / "build" / "ramp_drop.net.xml").is_file()

    register_configs()
    conf = Path(__file__).resolve().parents[1] / "conf"
    with initialize_config_dir(str(conf), version_base="1.3"):
        cfg = compose("config", ["+experiment=rg", f"env.sim.scenario={road}", "smoke=true", f"out_dir={tmp_path / 'run'}"])
    record = run(cfg)
    assert record["iteration"] == 2 and record["eval"]["trips"] > 0

    headroom.main([str(road), "--set", "window_begin=3000", "--set", "window_end=3240", "--kinds", "fixed",
                   "--fixed", "4", "--fixed-sobol", "0", "--corners", "0", "--objectives", "efficiency",
                   "--val-seeds", "10001", "--test-seeds", "20001", "20002", "--out", str(tmp_path / "headroom"),
                   "--jobs", "1", "--no-progress"])  # fmt: skip
    rows = json.loads(next((tmp_path / "headroom").glob("ramp_drop*/rows.json")).read_text())
    plan = next(r for r in rows if r["kind"] == "fixed")
    assert plan["evaluations"] == 4 and len(plan["plan"][0]) == 3  # one limit per controlled lane

    box = ",".join(f"{v:.2f}" for v in plan["plan"][0])
    evaluate.main([str(tmp_path / "run"), "--episodes", "1", "--fixed", box, "--out", str(tmp_path / "eval")])
    methods = {line.split("|")[1].strip() for line in (tmp_path / "eval" / "table.md").read_text().splitlines()[2:]}
    assert {"no_vsl", "rg"} <= methods and any(m.startswith("fixed") for m in methods), methods

    out = replay.main([str(tmp_path / "run" / "policy.pt"), "--seed", "20001", "--no-progress"])
    assert len(out["rows"]) == 8 and all(len(r["limits"]) == 3 for r in out["rows"])  # 240 s of 30-s decisions

    _policy_on_other_roads(tmp_path, str(tmp_path / "run" / "policy.pt"), capsys)


#: A user's own route file for the guide's road: its types, two routes and two flows.
OWN_ROUTES = """<routes>
    <vType id="car" vClass="passenger" carFollowModel="EIDM"/>
    <route id="through" edges="e1 e2 e3 e4 e5 e6 e7"/>
    <route id="joining" edges="r1 r2 e5 e6 e7"/>
    <flow id="main" type="car" route="through" begin="0" end="3300" vehsPerHour="4200" departLane="random" departSpeed="max"/>
    <flow id="ramp" type="car" route="joining" begin="0" end="3300" vehsPerHour="700" departSpeed="max"/>
</routes>
"""


def _own_routes_road(folder: Path, routes: str = OWN_ROUTES) -> Path:
    road = guide_road(folder)
    (folder / "own.rou.xml").write_text(routes)
    data = yaml.safe_load(road.read_text())
    del data["vehicle_types"], data["heavy_types"]
    data["demand"] = {"route_file": "own.rou.xml"}
    road.write_text(yaml.safe_dump(data, sort_keys=False))
    return road


def test_a_road_with_its_own_route_file_runs_it_as_it_is(tmp_path):
    from dvs_rg.envs.merge_env import make_env

    road = _own_routes_road(tmp_path / "myroad")
    sim = SimConfig(scenario=str(road), window_begin=3000, window_end=3120, warmup_begin=2700)
    spec = sim.spec()
    assert spec.own_routes and spec.demand_end == 3300.0 and spec.origins == ()
    assert build_demand(spec, 1).read_text() == build_demand(spec, 2).read_text() == OWN_ROUTES
    env = make_env(sim, seed=0)
    try:
        td = env.rollout(sim.steps_per_episode)
        assert td["next", "metrics"][-1]["tts_system"].item() > 0  # its flows drove through
    finally:
        env.close()
    with pytest.raises(ConfigError, match=r"driver='eidm' is not allowed: road 'ramp_drop' brings its own route file"):
        SimConfig(scenario=str(road), window_begin=3000, window_end=3120, driver="eidm")
    with pytest.raises(ConfigError, match=r"window_end=3600 is not allowed: .*ends at 3300.0 s"):
        SimConfig(scenario=str(road), window_begin=3000, window_end=3600)


def test_a_route_file_off_the_network_is_refused_with_one_line(tmp_path):
    road = _own_routes_road(tmp_path / "myroad", OWN_ROUTES.replace('edges="r1 r2 e5', 'edges="r1 e5'))
    with pytest.raises(RoadError, match=r"demand.route_file route joining.edges=.* is not allowed: a connected route"):
        SimConfig(scenario=str(road), window_begin=3000, window_end=3120)


def test_a_roads_own_window_applies_where_the_config_leaves_the_default(tmp_path):
    road = guide_road(tmp_path / "myroad")
    data = yaml.safe_load(road.read_text())
    data["simulation"] = {"window_begin": 3600, "window_end": 7200, "warmup_begin": 3000, "control_interval": 60}
    road.write_text(yaml.safe_dump(data, sort_keys=False))
    sim = SimConfig(scenario=str(road))
    assert (sim.window_begin, sim.window_end, sim.warmup_begin, sim.control_interval) == (3600, 7200, 3000, 60)
    assert SimConfig(scenario=str(road), window_end=3900).window_end == 3900  # a setting of one's own wins
    data["simulation"] = {"window_length": 600}
    road.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(RoadError, match=r"simulation.window_length=600 is not allowed: one of \['window_begin'"):
        SimConfig(scenario=str(road))


def test_the_gymnasium_env_takes_a_road_file(tmp_path):
    import gymnasium as gym

    import dvs_rg  # noqa: F401 (registers the env)

    road = guide_road(tmp_path / "myroad")
    env = gym.make("dvs_rg/Merge-v0", road=str(road), window_begin=3000, window_end=3060)
    try:
        assert env.observation_space.shape == (28,) and env.action_space.shape == (3,)  # 14 lanes, 3 limits
    finally:
        env.close()
