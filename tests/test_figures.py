"""Figures stay readable at the README's width: grids of panels, not one long row."""

from __future__ import annotations

import numpy as np
from matplotlib.image import imread

from dvs_rg.evaluation.figures import box_plots, headroom_figure, time_space

AREAS = {"MI": list(range(5)), "DSA": list(range(5, 10)), "AA": list(range(10, 15)), "RI": [15],
         "MA": list(range(16, 22))}  # fmt: skip
METHODS = ["no_vsl", "rule", "mtfc", "rg", "ppo", "td3", "td3lvsl"]


def test_time_space_is_a_grid_of_panels_at_readable_width(tmp_path):
    rng = np.random.default_rng(0)
    speeds = {m: rng.uniform(5, 33, (80, 22)) for m in METHODS}
    path = time_space(speeds, [f"lane{i}" for i in range(22)], 30, 3000, tmp_path, AREAS, seed=20001)
    height, width = imread(path).shape[:2]
    assert width <= 1400 and height < 1.2 * width  # 7 panels in 3 columns, not 7 in a row


def test_time_space_names_its_seed_and_every_lane(tmp_path, monkeypatch):
    import matplotlib.figure

    texts: list[str] = []
    save = matplotlib.figure.Figure.savefig

    def keep(fig, *args, **kwargs):
        texts.extend(t.get_text() for t in fig.findobj(lambda o: hasattr(o, "get_text")))
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    speeds = {"no_vsl": np.full((80, 22), 20.0)}
    time_space(speeds, [f"e{i // 4}_{i % 4}" for i in range(22)], 30, 3000, tmp_path, AREAS, seed=20007)
    assert "demand seed 20007" in texts
    assert {f"e{i // 4}_{i % 4}" for i in range(22) if i != 15} <= set(texts)  # RI is not drawn


def test_box_plots_and_headroom_figures_fit_the_readme(tmp_path):
    rng = np.random.default_rng(1)
    rows = [{"method": m, "seed": s, "tts_system": rng.normal(120, 5), "tst": 1.0, "awt": 1.0, "bt": 1.0,
             "npc": 1.0, "delay": 1.0} for m in METHODS for s in range(4)]  # fmt: skip
    assert imread(box_plots(rows, tmp_path)).shape[1] <= 1400
    summary = [{"scenario": s, "kind": k, "objective": o, "tts_system_change_pct": -1.0, "ci_low_pct": -2.0,
                "ci_high_pct": 0.0, "npc_change_pct": 1.0, "npc_ci_low_pct": None, "npc_ci_high_pct": None}
               for s in ("paper", "lanedrop") for k in ("fixed", "per_seed") for o in ("efficiency", "safety")]  # fmt: skip
    assert imread(headroom_figure(summary, tmp_path / "headroom.png")).shape[1] <= 1400
