"""Does reading the traffic pay? The feedback study on a preset whose peak comes and goes.

``python -m benchmarks.state_dependent lanedrop_eidm_peak [--validation 6] [--sobol 8] [--cmaes 8]``

On a preset with ``peak_level`` (``conf/scenario/lanedrop_eidm_peak.yaml``) each demand
seed has its own peak, at a time no plan knows. :func:`peak_study` fits, on validation seeds
only, each with the headroom study's box search (:func:`dvs_rg.studies.search.box_search`):

- **constant**: the best plan held all episode (every corner, Sobol points, CMA-ES);
- **clock**: the best time-of-day plan, a fitted plan on over a fitted ``[on, off)`` of the
  window and v_max outside it: it knows the clock, not the traffic;
- **switch**: the switching feedback reference (:mod:`dvs_rg.algorithms.switch`): a fitted
  plan while the mean lane occupancy is at a fitted threshold or above, until it falls to
  a fitted lower one, v_max otherwise (``--min-hold`` intervals between switches);
- **oracle**: an upper bound: a fitted plan over each seed's own peak, known in advance
  (:class:`~dvs_rg.algorithms.baselines.OnsetPlan`), from a fitted lead before its ramp up
  to a fitted lag after its ramp down. A preset without a seeded peak (``lanedrop_eidm``:
  one schedule for every seed) has none: there is nothing to know in advance.

The constant plan may also be given rather than fitted (``constant_plan``: ``--constant
headroom``, the headroom study's whole-box plan), so that the study compares with the plan
the preset's other tables use.

The clock, switch and oracle searches start from the constant plan (on all episode; for
the switch, at its lowest threshold), so each is at least as good as it on validation
seeds, and from the constant plan over a coarse grid of their own dimensions
(:data:`GRIDS`); then Sobol points and CMA-ES over their whole box. With ``--refine-plans``
a second stage (:func:`refine_plan`) searches their plan again, every corner and CMA-ES, with their own
dimensions held: the plan that pays while a controller is on is not the one held all day. All are scored with No-VSL and
lane MTFC (default gains) on the test seeds, paired per seed; ``NAME_minus_constant`` and
``switch_minus_clock`` are the paired gaps. Episodes are cached like the other studies'.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dvs_rg.algorithms.baselines import ClockPlan, OnsetPlan, PiecewisePlan
from dvs_rg.config.controller_settings import SwitchConfig
from dvs_rg.config.metric_registry import COLUMNS
from dvs_rg.core.errors import check
from dvs_rg.core.numbers import interval, signed
from dvs_rg.evaluation.paired import paired_differences
from dvs_rg.sim.config import SimConfig
from dvs_rg.studies.search import box_search

#: ``run(factory, seeds)``: one episode row per seed for a controller factory (None: No-VSL).
Runner = Callable[[object, list[int]], list[dict]]
#: The fitted controllers, in the tables' order.
FITTED = ("constant", "clock", "switch", "oracle")
#: The switch's thresholds: the occupancy to switch on at, and off as a share of it.
SWITCH_ON = (0.02, 0.3)
SWITCH_OFF_SHARE = (0.3, 0.95)
#: The oracle's lead before a peak's ramp up and lag after its ramp down (minutes).
ORACLE_LEAD = (-20.0, 20.0)
ORACLE_LAG = (-20.0, 30.0)


@dataclass(frozen=True)
class Family:
    """A fitted controller: its search box (the plan's lanes first) and its factory of a point."""

    name: str
    low: tuple[float, ...]
    high: tuple[float, ...]
    build: Callable[[np.ndarray], object]


def onset_half(sim: SimConfig, seed: int) -> str:
    """Whether seed ``seed``'s peak starts in the "early" or the "late" half of ``peak_onset``:
    the validation seeds are drawn from both halves in equal numbers."""
    low, high = sim.peak_onset
    return "early" if sim.peak(seed).onset - sim.window_begin < (low + high) / 2 else "late"


def _interval(sim: SimConfig, minutes: float) -> int:
    """``minutes`` as whole control intervals (s): fitted times land on the control grid."""
    return int(round(minutes * 60 / sim.control_interval)) * sim.control_interval


def families(sim: SimConfig, lanes: int, min_hold: int = 4) -> dict[str, Family]:
    """The fitted controllers of the study on ``sim`` with ``lanes`` controlled lanes: the
    four of :data:`FITTED`, or without the oracle on a preset with no seeded peak (one
    demand schedule for every seed: there is no peak to know in advance)."""
    lo, hi = (sim.v_min,) * lanes, (sim.v_max,) * lanes
    window = (sim.window_end - sim.window_begin) / 60

    def plan(x) -> tuple[float, ...]:
        return tuple(round(float(v), 4) for v in x[:lanes])

    def constant(x):
        return PiecewisePlan((plan(x),), sim.window_begin, sim.window_end)

    def clock(x):
        return ClockPlan(
            plan(x),
            sim.window_begin + _interval(sim, x[lanes]),
            sim.window_begin + _interval(sim, x[lanes + 1]),
        )

    def switch(x):
        on = round(float(x[lanes]), 4)
        config = SwitchConfig(
            on=on, off=round(on * float(x[lanes + 1]), 4), min_hold=min_hold, plan=list(plan(x))
        )
        return switch_policy(config)

    def oracle(x):
        return OnsetPlan(plan(x), _interval(sim, x[lanes]), _interval(sim, x[lanes + 1]), sim)

    found = {
        "constant": Family("constant", lo, hi, constant),
        "clock": Family("clock", (*lo, 0.0, 0.0), (*hi, window, window), clock),
        "switch": Family(
            "switch",
            (*lo, SWITCH_ON[0], SWITCH_OFF_SHARE[0]),
            (*hi, SWITCH_ON[1], SWITCH_OFF_SHARE[1]),
            switch,
        ),  # fmt: skip
    }
    if sim.peak_level is not None:
        found["oracle"] = Family(
            "oracle", (*lo, ORACLE_LEAD[0], ORACLE_LAG[0]), (*hi, ORACLE_LEAD[1], ORACLE_LAG[1]), oracle
        )
    return found


def switch_policy(config: SwitchConfig):
    """The switching reference's factory with ``config`` (picklable; cached by its config)."""
    from dvs_rg.evaluation.methods import controller_policy

    return controller_policy("switch", config)


#: Each family's first points beside the constant plan (their plan: the constant one): a
#: coarse grid over the dimensions that the constant plan lacks, so that the search's first
#: look covers them before Sobol points and CMA-ES spread over the whole box.
GRIDS: dict[str, tuple[tuple[float, float], ...]] = {
    "clock": ((0.1, 0.7), (0.1, 0.9), (0.2, 0.8), (0.3, 0.9)),  # on, off (shares of the window)
    "switch": ((0.05, 0.7), (0.08, 0.7), (0.11, 0.7), (0.15, 0.7)),  # on (occupancy), off as its share
    "oracle": ((0.0, 0.0), (-5.0, 20.0), (5.0, 5.0), (0.0, 30.0)),  # lead, lag (min)
}


def starts(family: Family, constant_plan: list[float]) -> list[list[float]]:
    """Where a family's search starts: the constant plan on all episode long (for the switch:
    at its lowest threshold; for the oracle: the whole peak and 10 min after), then the
    constant plan over :data:`GRIDS` (the clock's shares scaled to its window in minutes)."""
    if family.name == "constant":
        return []
    first = {"clock": (family.low[-2], family.high[-1]), "switch": (family.low[-2], family.high[-1]),
             "oracle": (0.0, 10.0)}[family.name]  # fmt: skip
    grid = GRIDS[family.name]
    if family.name == "clock":  # its box's upper ends are the window's length in minutes
        grid = tuple((round(on * family.high[-2], 4), round(off * family.high[-1], 4)) for on, off in grid)
    return [[*constant_plan, *point] for point in (first, *grid)]


def _objective(rows: list[dict], base: list[dict]) -> float:
    """The searched score: the mean per-seed relative change of ``tts_system`` (lower is better)."""
    return float(np.mean([r["tts_system"] / b["tts_system"] - 1 for r, b in zip(rows, base, strict=True)]))


def fit(run: Runner, family: Family, seeds: list[int], base: list[dict], sobol: int, cmaes: int,
        start: list[list[float]] = ()) -> dict:  # fmt: skip
    """The best point of ``family`` on validation ``seeds``: its point, score and search."""
    result = box_search(lambda x: _objective(run(family.build(x), seeds), base), family.low, family.high,
                        sobol=sobol, cmaes=cmaes, seed=0, use_corners=family.name == "constant",
                        starts=start)  # fmt: skip
    return {"point": [round(float(v), 4) for v in result.best], "validation_change_pct": 100 * result.value,
            "evaluations": result.evaluations, "search": result.stage_counts()}  # fmt: skip


def refine_plan(run: Runner, family: Family, seeds: list[int], base: list[dict], first: dict, lanes: int,
                cmaes: int) -> dict:  # fmt: skip
    """The second stage of a family's fit: its plan searched again over the whole box (every
    corner, then CMA-ES from the best), its own dimensions held at the first stage's best,
    since the plan that pays while a controller is on differs from the one held all day.
    Returns the better stage's point, with both stages' evaluations."""
    point = np.array(first["point"])
    own = point[lanes:]

    def score(x: np.ndarray) -> float:
        return _objective(run(family.build(np.concatenate([x, own])), seeds), base)

    result = box_search(score, family.low[:lanes], family.high[:lanes], sobol=0, cmaes=cmaes, seed=0,
                        starts=[point[:lanes]])  # fmt: skip
    search = dict(first["search"])
    for stage, n in result.stage_counts().items():
        search[f"plan_{stage}"] = n
    better = 100 * result.value < first["validation_change_pct"]
    best = np.concatenate([result.best, own]) if better else point
    return {"point": [round(float(v), 4) for v in best],
            "validation_change_pct": 100 * result.value if better else first["validation_change_pct"],
            "evaluations": first["evaluations"] + result.evaluations, "search": search}  # fmt: skip


def describe(family: str, point: list[float], lanes: int, sim: SimConfig) -> dict:
    """A fitted point in words: its plan, and its window, thresholds or offsets."""
    plan = point[:lanes]
    if family == "clock":
        return {"plan": plan, "on_s": sim.window_begin + _interval(sim, point[lanes]),
                "off_s": sim.window_begin + _interval(sim, point[lanes + 1])}  # fmt: skip
    if family == "switch":
        on = round(point[lanes], 4)
        return {"plan": plan, "on": on, "off": round(on * point[lanes + 1], 4)}
    if family == "oracle":
        return {
            "plan": plan,
            "lead_s": _interval(sim, point[lanes]),
            "lag_s": _interval(sim, point[lanes + 1]),
        }
    return {"plan": plan}


def peak_study(
    run: Runner,
    sim: SimConfig,
    lanes: int,
    *,
    validation: list[int],
    test_seeds: list[int],
    sobol: int = 8,
    cmaes: int = 8,
    min_hold: int = 4,
    refine: bool = False,
    extra: dict[str, object] | None = None,
    fams: dict[str, Family] | None = None,
    constant_plan: list[float] | None = None,
) -> dict:
    """Fit the controllers of :func:`families` on ``validation`` (``refine``: with the second
    stage of :func:`refine_plan`), then score them, No-VSL and ``extra`` (factories by name)
    on ``test_seeds``, paired. ``constant_plan``: the constant plan as given (a plan fitted
    elsewhere, scored on ``validation`` only), not searched again. Returns the study's record."""
    fams = fams or families(sim, lanes, min_hold)
    base = run(None, validation)
    if constant_plan is None:
        fitted = {"constant": fit(run, fams["constant"], validation, base, sobol, cmaes)}
    else:
        point = [round(float(v), 4) for v in constant_plan]
        check(len(point) == lanes, "constant_plan", constant_plan, f"{lanes} limits (m/s), one per controlled lane")
        score = _objective(run(fams["constant"].build(np.array(point)), validation), base)
        fitted = {"constant": {"point": point, "validation_change_pct": 100 * score, "evaluations": 1,
                               "search": {"given": 1}}}  # fmt: skip
    plan = fitted["constant"]["point"][:lanes]
    for name in [n for n in FITTED[1:] if n in fams]:
        first = fit(run, fams[name], validation, base, sobol, cmaes, starts(fams[name], plan))
        fitted[name] = refine_plan(run, fams[name], validation, base, first, lanes, cmaes) if refine else first
    for name, f in fitted.items():
        f.update(describe(name, f["point"], lanes, sim))
    rows: list[dict] = []
    controllers = {
        "no_vsl": None,
        **{n: fams[n].build(np.array(f["point"])) for n, f in fitted.items()},
        **(extra or {}),
    }
    for method, factory in controllers.items():
        rows += [
            {**r, "method": method, "seed": s}
            for r, s in zip(run(factory, test_seeds), test_seeds, strict=True)
        ]
    metrics = tuple(m for m in COLUMNS if all(m in r for r in rows))
    record = {"validation_seeds": list(validation), "test_seeds": list(test_seeds), "min_hold": min_hold,
              "refine_plans": refine,
              "fitted": fitted, "constant": fitted["constant"], "paired": paired_differences(rows, metrics)}  # fmt: skip
    for name in (*list(fitted)[1:], *(extra or {})):
        record[f"{name}_minus_constant"] = gap(rows, metrics, name, "constant")
    record["switch_minus_clock"] = gap(rows, metrics, "switch", "clock")
    record["rows"] = rows
    return record


def gap(rows: list[dict], metrics: tuple[str, ...], method: str, baseline: str) -> dict | None:
    """``method − baseline``, paired on the seeds of both."""
    found = paired_differences(
        [r for r in rows if r["method"] in (method, baseline)], metrics, baseline=baseline
    )
    return found[0] if found else None


SHOWN = ("tts_system", "trips", "tst", "awt")


def _cell(e: dict, m: str) -> str:
    return f"{interval(e[f'{m}_diff'], e[f'{m}_lo'], e[f'{m}_hi'])} ({signed(e[f'{m}_diff_%'], 1)} %)"


def markdown(name: str, record: dict, title: bool = True) -> str:
    """The study's tables: the fitted controllers, the paired changes and the gaps (under a
    title, or without one: ``table.md``, which the docs hold as a block)."""
    lines = [f"# Does reading the traffic pay? `{name}`", ""] if title else []
    lines += [f"Fitted on {len(record['validation_seeds'])} validation seeds "
             f"({record['validation_seeds'][0]}-{record['validation_seeds'][-1]}), scored on "
             f"{len(record['test_seeds'])} test seeds, paired.", "",
             "| controller | fitted | plan (m/s) | validation tts_system | evaluations |", "|---|---|---|---|---|"]  # fmt: skip
    for fam, f in record["fitted"].items():
        plan = ", ".join(f"{v:.2f}" for v in f["plan"])
        how = {"constant": "held all episode" + (" (given, not searched)" if "given" in f["search"] else ""),
               "clock": f"on over {f.get('on_s')}-{f.get('off_s')} s",
               "switch": f"on at occupancy ≥ {f.get('on')}, off at ≤ {f.get('off')} (hold {record['min_hold']})",
               "oracle": f"on from {f.get('lead_s')} s after its ramp up begins to {f.get('lag_s')} s after its "
                         "ramp down ends"}[fam]  # fmt: skip
        lines.append(f"| {fam} | {how} | {plan} | {signed(f['validation_change_pct'], 1)} % | {f['evaluations']} |")
    lines += ["", "Against No-VSL, 95 % CI:", "",
              "| method | " + " | ".join(f"{m} change [CI]" for m in SHOWN) + " | seeds better (tts) |",
              "|---|" + "---|" * (len(SHOWN) + 1)]  # fmt: skip
    for e in record["paired"]:
        cells = [_cell(e, m) for m in SHOWN if f"{m}_diff" in e]
        lines.append(
            f"| {e['method']} | " + " | ".join(cells) + f" | {e['tts_system_better']}/{e['seeds']} |"
        )
    lines += ["", "The gaps, paired on the test seeds (95 % CI):", "",
              "| gap | tts_system (veh·h) | tst | awt | seeds better |", "|---|---|---|---|---|"]  # fmt: skip
    for key, e in record.items():
        if (key.endswith("_minus_constant") or key == "switch_minus_clock") and e:
            cells = [_cell(e, m) for m in ("tts_system", "tst", "awt")]
            lines.append(f"| {key} | " + " | ".join(cells) + f" | {e['tts_system_better']}/{e['seeds']} |")
    return "\n".join(lines) + "\n"


def trace(factory, env_cfg, seed: int) -> dict:
    """One replayed episode of ``factory``: per interval its start (s), posted limits and the
    vehicles in the system (from the running ``tts_system``)."""
    import contextlib
    import io

    from dvs_rg.evaluation.replay import replay

    with contextlib.redirect_stdout(io.StringIO()):
        result = replay(("trace", "trace", factory, env_cfg), seed, progress=False)
    rows = result["rows"]
    tts = np.array([0.0] + [r["tts_system"] for r in rows])
    dt = np.array([r["end"] - r["start"] for r in rows], dtype=float)
    return {"start": [r["start"] for r in rows], "limits": [r["limits"] for r in rows],
            "vehicles": (np.diff(tts) * 3600 / dt).round(1).tolist(), "metrics": result["metrics"]}  # fmt: skip


def figure(traces: dict[str, dict], sim: SimConfig, seed: int, base_volume: float, path) -> object:
    """The posted limits over time of each traced controller, under the demand and the
    vehicles in the system (No-VSL's and each controller's)."""
    from dvs_rg.evaluation.figures import _pyplot, _save

    plt = _pyplot()
    shown = [n for n in traces if n != "no_vsl"]
    fig, axes = plt.subplots(
        1 + len(shown), 1, figsize=(9, 2.2 * (1 + len(shown))), sharex=True, squeeze=False
    )
    axes = axes[:, 0]
    t = np.arange(sim.window_begin, sim.window_end, 30) / 60
    peak = sim.peak(seed)
    top = axes[0]
    if peak is None:  # one schedule for every seed: the first origin's hourly volumes
        hourly = sim.spec().origins[0].hourly_volumes
        volume = np.array([hourly[min(int(m * 60) // 3600, len(hourly) - 1)] for m in t])
    else:
        volume = base_volume * peak.scale(t * 60)
    top.plot(t, volume, color="k", label="demand (veh/h)")
    top.set_ylabel("demand (veh/h)")
    twin = top.twinx()
    for name, tr in traces.items():
        twin.plot(np.array(tr["start"]) / 60, tr["vehicles"], label=f"{name}: vehicles in system")
    twin.set_ylabel("vehicles")
    twin.legend(loc="upper right", fontsize=7)
    top.set_title(f"demand seed {seed}: the preset's schedule (the same for every seed)" if peak is None
                  else f"demand seed {seed}: peak ×{peak.level:.2f} from {peak.onset} s for {peak.duration} s")
    for ax, name in zip(axes[1:], shown, strict=True):
        limits = np.array(traces[name]["limits"])
        for j in range(limits.shape[1]):
            ax.step(np.array(traces[name]["start"]) / 60, limits[:, j], where="post", label=f"lane {j}")
        ax.set_ylabel("limit (m/s)")
        ax.set_ylim(sim.v_min - 1, sim.v_max + 1)
        ax.set_title(f"{name}: tts_system {traces[name]['metrics']['tts_system']:.1f} veh·h", fontsize=9)
        if peak is not None:
            ax.axvspan((peak.onset - peak.ramp) / 60, (peak.end + peak.ramp) / 60, color="0.9")
    axes[1].legend(loc="lower right", fontsize=7, ncol=4)
    axes[-1].set_xlabel("simulation time (min)")
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out
