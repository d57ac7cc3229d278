"""The cache command (``python -m dvs_rg.cache show|clear``) and the mode of written files."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from dvs_rg.core import cache
from dvs_rg.core.files import atomic_write_text, current_umask

#: The cache is documented in the guide the README links (docs/guide/episodes.md "What an episode is").
GUIDE = Path(__file__).resolve().parents[1] / "docs" / "guide" / "episodes.md"


@pytest.fixture
def fake_cache(tmp_path, monkeypatch) -> Path:
    """A cache with one entry in each part and a file of the user's that is not the cache's."""
    root = tmp_path / "cache"
    for part, size in (("networks", 1000), ("demand", 3_000_000), ("states", 100_000), ("native", 50_000)):
        (root / part / "0123456789abcdef").mkdir(parents=True)
        (root / part / "0123456789abcdef" / "file.xml").write_bytes(b"x" * size)
    (root / "notes.txt").write_text("mine")
    monkeypatch.setenv("DVS_RG_CACHE", str(root))
    return root


def test_show_names_the_folder_and_each_part_with_its_size(fake_cache, capsys):
    assert cache.main(["show"]) == 0
    out = capsys.readouterr().out
    assert str(fake_cache) in out and "$DVS_RG_CACHE" in out
    lines = {line.split()[0]: line for line in out.splitlines()[1:5]}
    assert "1 entries" in lines["networks/"] and "1 kB" in lines["networks/"]
    assert "3.0 MB" in lines["demand/"] and "100 kB" in lines["states/"] and "50 kB" in lines["native/"]
    assert "total 3.2 MB" in out


def test_clear_removes_the_named_parts_then_all_and_nothing_else(fake_cache, capsys):
    assert cache.main(["clear", "demand"]) == 0
    assert "3.0 MB freed" in capsys.readouterr().out
    assert not (fake_cache / "demand").exists() and (fake_cache / "states").exists()
    assert cache.main(["clear"]) == 0
    assert sorted(p.name for p in fake_cache.iterdir()) == ["notes.txt"]  # not the cache's: kept
    assert cache.main(["show"]) == 0
    assert "total 0 kB" in capsys.readouterr().out


def test_an_unknown_part_is_refused_and_nothing_is_removed(fake_cache, capsys):
    with pytest.raises(SystemExit) as exc:
        cache.main(["clear", "demands"])
    assert exc.value.code == 2
    assert (
        "unknown cache part 'demands': the parts are networks, demand, states, native"
        in capsys.readouterr().err
    )
    assert (fake_cache / "demand").exists()


def test_show_does_not_create_a_missing_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("DVS_RG_CACHE", str(tmp_path / "none"))
    assert cache.main(["show"]) == 0
    assert not (tmp_path / "none").exists()


def test_the_guide_documents_the_cache_and_its_command():
    text = GUIDE.read_text()
    for needle in (
        "$DVS_RG_CACHE",
        "~/.cache/dvs-rg",
        "python -m dvs_rg.cache show",
        "python -m dvs_rg.cache clear",
    ):
        assert needle in text, needle


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o027, 0o640), (0o002, 0o664)])
def test_written_files_get_the_mode_the_umask_gives(tmp_path, umask, mode):
    """Readable by the user's group, as any tool's files are (mkstemp alone would make 0600)."""
    previous = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "out.txt", "x")
    finally:
        os.umask(previous)
    assert (tmp_path / "out.txt").stat().st_mode & 0o777 == mode


def test_the_umask_is_read_without_changing_it(monkeypatch):
    previous = os.umask(0o027)
    try:
        assert current_umask() == 0o027
        monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: "")  # no /proc: set and restore
        assert current_umask() == 0o027
        assert os.umask(0o027) == 0o027
    finally:
        os.umask(previous)
