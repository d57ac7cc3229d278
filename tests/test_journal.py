"""Nothing a long evaluation did is lost: finished episodes are kept as they finish, a rerun
goes on from them, Ctrl-C stops cleanly, and a folder that cannot be made fails at once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from dvs_rg.config.schemas import EnvConfig
from dvs_rg.core.errors import ConfigError
from dvs_rg.evaluation.evaluate import evaluate
from dvs_rg.evaluation.methods import rule_policy
from dvs_rg.rollout.journal import JOURNAL, EpisodeJournal
from tests.conftest import SHORT

ROOT = Path(__file__).resolve().parents[1]
SEEDS = [20001, 20002]


class FailsOnce:
    """DVS-Rule, but the first use (while ``flag`` is absent) stops like a Ctrl-C would."""

    def __init__(self, flag: Path) -> None:
        self.flag = flag

    def __call__(self, env):
        if not self.flag.exists():
            self.flag.touch()
            raise KeyboardInterrupt
        return rule_policy(env)


def _evaluate(out: Path, flag: Path | None = None):
    controllers = [("late", FailsOnce(flag))] if flag is not None else [("late", rule_policy)]
    return evaluate([], SEEDS, out, fixed=[[25.0] * 5], controllers=controllers)


@pytest.fixture(autouse=True)
def _short_window(monkeypatch):
    import dvs_rg.evaluation.evaluate as ev

    monkeypatch.setattr(ev, "baseline_env", lambda runs: EnvConfig(sim=replace(SHORT)))


def test_a_stopped_evaluation_goes_on_from_its_finished_episodes(tmp_path, capfd):
    stopped = tmp_path / "stopped"
    with pytest.raises(KeyboardInterrupt):
        _evaluate(stopped, tmp_path / "flag")
    journal = EpisodeJournal(stopped / JOURNAL)
    assert journal.resumed == 3 * len(SEEDS)  # no_vsl, rule and the plan ran before the stop
    assert not (stopped / "episodes.csv").exists()
    capfd.readouterr()
    _evaluate(stopped, tmp_path / "flag")
    assert f"{3 * len(SEEDS)} finished episodes kept" in capfd.readouterr().err
    assert not (stopped / JOURNAL).exists()  # every result written: the journal goes
    fresh = tmp_path / "fresh"
    _evaluate(fresh)
    assert (stopped / "episodes.csv").read_text() == (fresh / "episodes.csv").read_text()


def test_kept_episodes_serve_a_later_evaluation_with_more_methods(tmp_path, capfd):
    out = tmp_path / "eval"
    evaluate([], SEEDS, out, controllers=[], keep_episodes=True)
    assert EpisodeJournal(out / JOURNAL).resumed == 2 * len(SEEDS)  # no_vsl and rule, kept
    capfd.readouterr()
    _evaluate(out)  # adds the plan and "late", DVS-Rule under another name: only the plan runs
    assert f"{3 * len(SEEDS)} finished episodes kept" in capfd.readouterr().err
    fresh = tmp_path / "fresh"
    _evaluate(fresh)
    assert (out / "episodes.csv").read_text() == (fresh / "episodes.csv").read_text()


def test_a_torn_last_line_is_ignored(tmp_path):
    journal = EpisodeJournal(tmp_path / JOURNAL)
    journal.add("a", {"seed": 1, "tts_system": 2.0}, [[1.0, 2.0]])
    with (tmp_path / JOURNAL).open("a") as f:
        f.write('{"key": "b", "row": {"se')
    again = EpisodeJournal(tmp_path / JOURNAL)
    assert set(again.done) == {"a"} and again.done["a"][0]["tts_system"] == 2.0


def test_an_out_folder_that_cannot_be_made_fails_before_any_episode():
    with pytest.raises(ConfigError, match="--out"):
        evaluate([], SEEDS, Path("/proc/dvs_rg_eval"), controllers=[])
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "dvs_rg.evaluate", "--out", "/proc/dvs_rg_eval", "--seeds", "20001"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert proc.returncode == 2 and "/proc/dvs_rg_eval" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert time.perf_counter() - start < 60  # no episode ran


#: ``python -m dvs_rg.evaluate`` with 10-minute episodes (20 decisions), not the paper's 40.
TEN_MINUTE_EVALUATE = """
import sys
import dvs_rg.evaluation.evaluate as ev
from dvs_rg.config.schemas import EnvConfig
from dvs_rg.sim.config import SimConfig
ev.baseline_env = lambda runs: EnvConfig(sim=SimConfig(window_begin=3000, window_end=3600))
ev.main(sys.argv[1:])
"""


def test_ctrl_c_on_two_jobs_keeps_the_finished_episodes_and_says_so(tmp_path):
    out = tmp_path / "eval"
    cmd = [sys.executable, "-c", TEN_MINUTE_EVALUATE, "--out", str(out), "--jobs", "2", "--seeds",
           *map(str, range(20001, 20007)), "--fixed", "20,20,20,20,20"]  # fmt: skip
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    # SIGINT as a terminal leaves it: a shell's background job (nohup make test &) ignores
    # SIGINT, its children inherit that, and Python then installs no KeyboardInterrupt
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    journal = out / JOURNAL
    deadline = time.time() + 240
    while time.time() < deadline and not (journal.exists() and journal.read_text().count("\n") >= 2):
        time.sleep(0.5)
    assert journal.exists(), "no episode finished within the time allowed"
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: to the whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "InvalidStateError" not in err
    assert "finished episodes are kept" in err
    assert len(err.splitlines()) < 10
    assert EpisodeJournal(journal).resumed >= 2


def test_the_same_episode_under_another_name_or_a_no_fault_profile_has_one_key():
    from dvs_rg.config.schemas import FaultConfig
    from dvs_rg.rollout.journal import episode_key

    env = EnvConfig(sim=SHORT)
    key = episode_key("rule", rule_policy, env, 20001, None)
    assert episode_key("rule_from_another_folder", rule_policy, env, 20001, FaultConfig(kind="none")) == key
    assert episode_key("rule", rule_policy, env, 20001, FaultConfig(kind="dropout", rate=0.1)) != key
    assert episode_key("rule", rule_policy, env, 20002, None) != key
