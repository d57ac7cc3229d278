"""Keep finished training runs small enough to commit: ``python -m dvs_rg.archive FOLDER...``.

A study that outlives a session (``make reproduce``: 18 runs, longer than a session) keeps
its run folders under ``benchmarks/results/``, and each session commits what it finished.
A finished run holds its actor three times: in ``checkpoint.pt`` (the last), ``best.pt`` and
``policy.pt`` (both the one selected on the validation seeds). Archiving it keeps one copy,
``policy.pt``: ``checkpoint.pt`` drops the learner's state (optimisers, a replay buffer)
and the last actor, keeping the iteration, the history and the config, and ``best.pt``
goes once it is checked to hold ``policy.pt``'s actor. Evaluation, replay and
``dvs_rg.report`` read an archived run as before (its policy from ``policy.pt``; the last
policy, ``--checkpoint last``, is gone, and asking for it says so), and ``resume=auto`` sees
it complete. A run still in progress is left whole, so the next session resumes it. The
TensorBoard and CSV logs stay on disk.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dvs_rg.training.checkpoint import BEST, load_checkpoint, save_checkpoint

#: The key that marks an archived checkpoint (its learner state is gone).
ARCHIVED = "archived"
#: Where an archived checkpoint's actor is kept instead of in it (its ``actor`` is empty).
ACTOR_IN = "actor_in"


def archive_run(run_dir: Path) -> str:
    """Archive the run in ``run_dir`` if it is finished; returns what was done: ``archived``,
    ``already archived`` or ``in progress (iteration i of n): kept whole``."""
    from dvs_rg.training.policy import POLICY  # torchrl loads to archive, not to read ARCHIVED

    run_dir = Path(run_dir)
    path = run_dir / "checkpoint.pt"
    state = load_checkpoint(path, resume=True)
    done, total = state["iteration"], int(state["config"]["algo"]["iterations"])
    best, policy = run_dir / BEST, run_dir / POLICY
    if done < total:
        return f"in progress (iteration {done} of {total}): kept whole"
    if state.get(ACTOR_IN):
        return "already archived"
    slim = policy.is_file() and _same_actor(policy, best)
    if state.get(ARCHIVED) and not slim:  # archived before policy files: its actor stays here
        return "already archived"
    state = {k: v for k, v in state.items() if k not in ("format", "version")}
    state = {**state, "learner": {}, ARCHIVED: True}
    if slim:  # the selected actor lives on in policy.pt alone
        state = {**state, "actor": {}, ACTOR_IN: POLICY}
    save_checkpoint(path, state)  # atomic: never half-written
    if slim and best.exists():
        best.unlink()
    return "archived"


def _same_actor(policy: Path, best: Path) -> bool:
    """Whether ``best.pt`` (if still there) holds the actor of the policy file."""
    if not best.exists():
        return True
    import torch

    from dvs_rg.training.policy import load_policy

    mine, theirs = load_policy(policy)["actor"], load_checkpoint(best)["actor"]
    return mine.keys() == theirs.keys() and all(torch.equal(mine[k], theirs[k]) for k in mine)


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
