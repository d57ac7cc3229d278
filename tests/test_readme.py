"""The README as a newcomer uses it: its Python snippets run as saved scripts, and its
commands read only what a fresh clone has (or what an earlier command of theirs made) and
write only to gitignored folders or to the committed results they regenerate."""

from __future__ import annotations

import ast
import importlib.util
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from dvs_rg.config.controllers import CONTROLLERS

ROOT = Path(__file__).resolve().parents[1]
#: The README and the pages it links for the rest (the guide's and the results' pages under
#: docs/guide/ and docs/results/): their commands are checked alike.
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*/*.md")), ROOT / "docs/RESULTS.md"]
README = "\n".join(p.read_text() for p in PAGES)


def blocks(language: str) -> list[str]:
    """The README's fenced code blocks in ``language``, in order."""
    return re.findall(rf"^```{language}\n(.*?)^```", README, flags=re.S | re.M)


def commands(block: str) -> list[list[str]]:
    """A bash block's commands as argument lists: continuations joined, comments dropped,
    and ``VAR=value`` lines substituted into the commands after them (a shell's own
    variable, such as ``$PWD``, stays as written)."""
    variables: dict[str, str] = {}
    out = []
    for line in block.replace("\\\n", " ").splitlines():
        words = shlex.split(line, comments=True)
        if len(words) == 1 and re.fullmatch(r"[A-Z_]+=\S+", words[0]):
            key, value = words[0].split("=", 1)
            variables[key] = value
        elif words:
            out.append([re.sub(r"\$([A-Z_]+)", lambda m: variables.get(m.group(1), m.group(0)), w) for w in words])
    return out


def module(words: list[str]) -> str | None:
    return words[words.index("-m") + 1] if "-m" in words else None


def outputs(words: list[str]) -> list[str]:
    """The folders a command writes: ``--out``, ``--snapshot``, ``hydra.*.dir=``."""
    found = [words[i + 1] for i, w in enumerate(words[:-1]) if w in ("--out", "--snapshot")]
    found += [w.split("=", 1)[1] for w in words if re.match(r"hydra\.(run|sweep)\.dir=", w)]
    return found


def inputs(words: list[str]) -> list[str]:
    """The run folders and policy files that an evaluate, report or replay command reads."""
    if module(words) not in ("dvs_rg.evaluate", "dvs_rg.report", "dvs_rg.replay"):
        return []
    rest = words[words.index("-m") + 2 :]
    found, reading = [], True  # positionals first, then --policy's values
    for w in rest:
        if w.startswith("-"):
            reading = w == "--policy"
        elif reading:
            found.append(w)
    return found


def tracked(path: str) -> bool:
    """Whether ``path`` (a file or a folder) holds anything that git tracks."""
    proc = subprocess.run(["git", "ls-files", "--", path], cwd=ROOT, capture_output=True, text=True)
    return bool(proc.stdout.strip())


def ignored(path: str) -> bool:
    probe = path.rstrip("/") + "/probe"
    return subprocess.run(["git", "check-ignore", "-q", "--no-index", probe], cwd=ROOT).returncode == 0


def test_the_readme_has_what_these_tests_read():
    assert len(blocks("python")) >= 2 and len(blocks("bash")) >= 5


@pytest.mark.parametrize("index", range(len(blocks("python"))))
def test_a_python_snippet_runs_as_a_saved_script(index, tmp_path):
    """Saved to a file and run, as a user would: no traceback, each line printed once (a
    spawned worker that re-ran the script would print it again), numbers rather than reprs."""
    code = blocks("python")[index]
    assert "window_end=" in code, "a README snippet runs on a short window (window_end=...)"
    if "make_parallel_env" in code:
        assert 'if __name__ == "__main__":' in code, "worker processes re-import the script"
    script = tmp_path / "snippet.py"
    script.write_text(code)
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=240
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    lines = proc.stdout.splitlines()
    assert lines and len(lines) == len(set(lines)), proc.stdout
    for line in lines:
        if line.startswith("{"):
            values = ast.literal_eval(line)  # plain numbers, not a TensorDict's repr
            assert values and all(isinstance(v, int | float) for v in values.values()), line
            assert "tts_system" in values


def test_readme_commands_name_modules_and_targets_that_exist():
    targets = set(re.findall(r"^([a-z][a-z_-]*):", (ROOT / "Makefile").read_text(), flags=re.M))
    for block in blocks("bash"):
        for words in commands(block):
            if module(words):
                assert importlib.util.find_spec(module(words)) is not None, words
            if words[0] == "make":
                assert words[1] in targets, words


def test_readme_commands_read_only_what_a_fresh_clone_has():
    """A run folder or policy file that a command reads is committed, a placeholder
    (``<time>``), a controller's name or made by an earlier command of the same block (or
    lies in a folder one made): never
    a run of ``make reproduce`` that a fresh clone lacks."""
    for block in blocks("bash"):
        made: list[str] = []
        for words in commands(block):
            for path in inputs(words):
                ok = (
                    "<" in path
                    or path in CONTROLLERS
                    or any(path.rstrip("/") == m.rstrip("/") or path.startswith(m.rstrip("/") + "/") for m in made)
                    or tracked(path)
                    or ((ROOT / path).exists() and not ignored(path))
                )
                assert ok, f"{' '.join(words)}: {path} is not in a fresh clone"
            made += outputs(words)


def test_readme_commands_write_to_gitignored_folders_or_the_results_they_regenerate():
    written = ["outputs/rg/seed0/now", "multirun/now"]  # train's own folders, without hydra.*.dir
    for block in blocks("bash"):
        for words in commands(block):
            written += outputs(words)
    assert {"eval/", "report/", "robustness/", "frames/", "bench/"} <= set(written)
    for path in written:
        assert path.startswith("benchmarks/results/") or ignored(path), f"{path} is not gitignored"


def test_the_makefile_takes_torch_from_the_index_the_user_names():
    """``TORCH_INDEX`` goes to the pip line that installs torch (and only with it set), so an
    ordinary machine can get the CPU build; ``make -n -B`` prints the recipe, runs nothing."""
    def torch_line(*args: str) -> str:
        out = subprocess.run(["make", "-n", "-B", ".venv/.installed", *args], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout  # fmt: skip
        return next(line for line in out.splitlines() if "torch==" in line)

    index = "https://download.pytorch.org/whl/cpu"
    assert torch_line(f"TORCH_INDEX={index}").split()[-2:] == ["--index-url", index]
    assert "--index-url" not in torch_line()
    assert f"TORCH_INDEX={index}" in (ROOT / "README.md").read_text()
