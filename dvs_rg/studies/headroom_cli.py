"""The headroom study's options: its kinds, objectives, seeds and budget, and its CLI's
parser, which a typo meets before torch and SUMO are imported."""

from __future__ import annotations

import argparse
from dataclasses import dataclass, fields
from pathlib import Path

from dvs_rg.config.presets import preset_path
from dvs_rg.config.seeds import HEADROOM_VALIDATION, STUDY_TEST
from dvs_rg.core.errors import ConfigError, check

KINDS = ("fixed", "piecewise", "feedback", "per_seed")
OBJECTIVES = ("efficiency", "safety")
#: The defaults (6 validation seeds and the :class:`Budget`) keep a study of both objectives
#: under an hour a scenario on 2 cores: about 800 episodes of 3-5 s in 2 processes.
VAL_SEEDS = HEADROOM_VALIDATION
TEST_SEEDS = STUDY_TEST


@dataclass
class Budget:
    """Evaluations per search (each on every validation seed) and the sizes of the study.

    An open-loop search (:func:`dvs_rg.studies.search.box_search`) evaluates every corner of the
    box (``corners=1``: 2^lanes plans; a piecewise plan holds each lane's corner over its
    segments), then ``*_sobol`` space-filling plans, then ``fixed``/``piecewise`` CMA-ES
    plans from the best so far."""

    fixed: int = 24
    fixed_sobol: int = 16
    piecewise: int = 32
    piecewise_sobol: int = 32
    corners: int = 1
    feedback: int = 8
    per_seed_seeds: int = 2
    per_seed_evals: int = 8
    segments: int = 4

    def __post_init__(self) -> None:
        for f in fields(self):
            low = 0 if f.name in ("fixed_sobol", "piecewise_sobol", "corners") else 1
            check(
                getattr(self, f.name) >= low,
                f"--{f.name.replace('_', '-')}",
                getattr(self, f.name),
                f"a number >= {low}",
            )
        check(self.corners in (0, 1), "--corners", self.corners, "1 (every corner of the box first) or 0")
        check(self.segments <= 16, "--segments", self.segments, "a number in [1, 16]")

    def open_loop(self, kind: str, lanes: tuple[str, ...]) -> int:
        """The evaluations of one open-loop search over the controlled ``lanes``."""
        sobol, cma = (self.fixed_sobol, self.fixed) if kind == "fixed" else (self.piecewise_sobol, self.piecewise)
        return self.corners * 2 ** len(corner_groups(lanes)) + sobol + cma


#: At most this many lanes get a corner each; beyond it lanes share their position's corner.
MOST_CORNER_LANES = 8


def corner_groups(lanes: tuple[str, ...]) -> list[list[int]]:
    """The controlled lanes that share a corner of the box: each its own, or, where 2^lanes
    is too many corners (``merge_eidm_wide``'s 15 lanes: 32768), the lanes of one position
    across the road (lane k of MI, DSA and AA: ``*_k``), 2^positions corners. The plans that
    gain hold a lane position slow or free all along (issue 21), which such corners cover."""
    if len(lanes) <= MOST_CORNER_LANES:
        return [[i] for i in range(len(lanes))]
    positions = sorted({lane.rpartition("_")[2] for lane in lanes}, key=lambda p: (len(p), p))
    return [[i for i, lane in enumerate(lanes) if lane.rpartition("_")[2] == p] for p in positions]


def parse(argv: list[str] | None, doc: str | None) -> tuple[argparse.ArgumentParser, argparse.Namespace]:
    """The headroom CLI's parser and its arguments (argparse's errors on a typo)."""
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.headroom", description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("scenario", nargs="*", help="presets of conf/scenario/ (or YAML paths)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a simulation value of the preset (SimConfig field); repeatable")  # fmt: skip
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/headroom"))
    parser.add_argument("--jobs", type=int, default=2, help="SUMO processes")
    parser.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                        help="run the episodes as Ray tasks (local instance, or the cluster at ADDRESS)")  # fmt: skip
    parser.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    parser.add_argument("--objectives", nargs="+", default=list(OBJECTIVES), choices=OBJECTIVES)
    parser.add_argument("--val-seeds", type=int, nargs="+", default=list(VAL_SEEDS))
    parser.add_argument("--test-seeds", type=int, nargs="+", default=list(TEST_SEEDS))
    for f in fields(Budget):
        parser.add_argument(f"--{f.name.replace('_', '-')}", type=int, default=f.default,
                            help=f"budget: {f.name} (default {f.default})")  # fmt: skip
    parser.add_argument("--summary-only", action="store_true", help="only gather OUT/*/rows.json")
    parser.add_argument("--baseline-only", action="store_true",
                        help="only No-VSL on the test seeds of each preset (OUT/PRESET/baseline.json)")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    for name in args.scenario:  # a typo is refused now, before the study's imports
        try:
            preset_path(name)
        except ConfigError as exc:
            parser.error(str(exc))
    return parser, args
