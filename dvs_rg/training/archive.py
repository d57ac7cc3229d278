"""Keep finished training runs small enough to commit: ``python -m dvs_rg.archive FOLDER...``.

A study that outlives a session (``make reproduce``: 18 runs, longer than a session) keeps
its run folders under ``benchmarks/results/``, and each session commits what it finished.
Archiving a finished run drops from its ``checkpoint.pt`` the learner's state (optimisers,
a replay buffer: what only further training reads) and keeps everything that evaluation,
``dvs_rg.report`` and ``resume=auto`` read: the actor, the history, the config, ``best.pt``
and ``history.json``. A rerun of the sweep then sees the run complete and skips it; a run
still in progress is left whole, so the next session resumes it. The TensorBoard and CSV
logs stay on disk; the results folder's ``.gitignore`` keeps them out of the repository.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dvs_rg.training.checkpoint import load_checkpoint, save_checkpoint

#: The key that marks an archived checkpoint (its learner state is gone).
ARCHIVED = "archived"


def archive_run(run_dir: Path) -> str:
    """Archive the run in ``run_dir`` if it is finished; returns what was done: ``archived``,
    ``already archived`` or ``in progress (iteration i of n): kept whole``."""
    path = Path(run_dir) / "checkpoint.pt"
    state = load_checkpoint(path, resume=True)
    done, total = state["iteration"], int(state["config"]["algo"]["iterations"])
    if state.get(ARCHIVED):
        return "already archived"
    if done < total:
        return f"in progress (iteration {done} of {total}): kept whole"
    state = {k: v for k, v in state.items() if k not in ("format", "version")}
    save_checkpoint(path, {**state, "learner": {}, ARCHIVED: True})  # atomic: never half-written
    return "archived"


def archive_all(folders: list[Path]) -> dict[Path, str]:
    """:func:`archive_run` for every run folder (one holding ``checkpoint.pt``) under ``folders``."""
    return {p.parent: archive_run(p.parent) for f in folders for p in sorted(Path(f).rglob("checkpoint.pt"))}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m dvs_rg.archive", description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", nargs="+", type=Path, help="run folders, or folders holding them")
    args = parser.parse_args(argv)
    done = archive_all(args.folders)
    if not done:
        parser.error(f"no run folders (with checkpoint.pt) under {[str(f) for f in args.folders]}")
    for run, what in done.items():
        size = sum(p.stat().st_size for p in run.glob("*.pt")) / 1024
        print(f"{run}: {what} ({size:.0f} KiB of .pt files)")


if __name__ == "__main__":
    main()
