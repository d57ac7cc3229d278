"""Training runs in the test's own process, for tests of what a run computes.

A ``python -m dvs_rg.train`` subprocess imports torch, torchrl and tensordict (about 9 s of
CPU here), and so does its forkserver before it forks the SUMO workers: a smoke run took
17-19 s as a command on an idle machine, and about 5 s here, where the pytest worker has
imported them once and keeps its forkserver. Tests of the command itself (its exit codes,
its messages, Hydra's folders and sweeps, signals and killed workers) run it as a
subprocess, as a user does.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def train_here(out: Path, *overrides: str) -> Path:
    """Train with ``overrides`` (as typed after ``python -m dvs_rg.train``) into ``out``, here;
    a resume goes on in the run it resumes. Returns ``out``."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from dvs_rg.training.train import run

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("config", overrides=[*overrides, f"out_dir={out}"])
    OmegaConf.resolve(cfg)
    run(cfg)
    return out
