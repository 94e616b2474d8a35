"""Output folders that never lose or mix runs (issue 12 item 1)."""

import json
import os
import subprocess
import sys
import time

import pytest

from silo.cli import main
from silo.outdir import OutputError, locked, slug


def _run(out, *extra):
    return main(["run", "tiny", "--out", str(out), "--quiet", *extra])


def test_a_folder_holding_a_run_is_refused_and_replaced_whole_with_overwrite(tmp_path, capsys):
    out = tmp_path / "r"
    assert _run(out) == 0
    first = (out / "summary.json").read_text()
    assert _run(out) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("already holds a run; give another --out, or --overwrite to replace it")
    assert "\n" not in err and (out / "summary.json").read_text() == first
    assert _run(out, "--overwrite", "--repeats", "2") == 0
    names = sorted(p.name for p in out.iterdir())
    assert "run.mcap" not in names and {"run_seed1.mcap", "run_seed2.mcap"} <= set(names)
    assert json.loads((out / "summary.json").read_text())["seeds"] == [1, 2]
    # nothing left beside it: no staging, old or lock files
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_a_file_as_out_is_one_line(tmp_path, capsys):
    f = tmp_path / "f"
    f.write_text("x")
    assert _run(f) == 2
    assert (
        capsys.readouterr().err.strip() == f"silo: error: --out {f}: is a file; expected a folder"
    )


def test_lock_refuses_a_second_writer_and_takes_over_a_stale_lock(tmp_path):
    target = tmp_path / "x"
    with (
        locked(target),
        pytest.raises(OutputError, match=r"x: in use by process \d+ on .*; wait for it"),
        locked(target, wait_s=0.2, poll_s=0.05),
    ):
        pass
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    import socket

    (tmp_path / "x.lock").write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname()}))
    with locked(target, wait_s=0):
        assert json.loads((tmp_path / "x.lock").read_text())["pid"] == os.getpid()
    assert not (tmp_path / "x.lock").exists()


@pytest.mark.parametrize(
    "name, want",
    [
        ("model silo/1", "model-silo-1"),
        ("../../etc", "etc"),
        ("a\nb", "a-b"),
        (".hidden", "hidden"),
        ("tiny", "tiny"),
    ],
)
def test_names_become_safe_file_names(name, want):
    assert slug(name) == want


def test_an_empty_name_is_refused():
    with pytest.raises(OutputError, match="expected letters or digits"):
        slug(" / ")


def test_two_writers_of_one_cache_entry_run_it_once(tmp_path):
    """Two validations into one --out: the second waits on the run's lock, then reuses it."""
    from concurrent.futures import ThreadPoolExecutor

    from silo.validation import simulate
    from silo_io.scenario_toml import builtin_text

    text = builtin_text("tiny").replace("fill_height_m = 0.20", "fill_height_m = 0.08")
    d = str(tmp_path / "runs" / "k")
    with ThreadPoolExecutor(2) as ex:
        outcomes = sorted(ex.map(lambda _: simulate(text, 1, d), range(2)))
    assert outcomes == ["reused", "simulated"]
    assert not (tmp_path / "runs" / "k.lock").exists()


def test_a_run_into_a_folder_with_other_contents_leaves_them(tmp_path):
    """--out holding other things (another tool's folder, a note) but no run: the run's files
    are added, nothing else is moved or deleted; --overwrite later replaces only run files."""
    out = tmp_path / "work"
    (out / "validation").mkdir(parents=True)
    (out / "validation" / "keep.txt").write_text("mine")
    (out / "notes.md").write_text("notes")
    assert _run(out) == 0
    assert (out / "validation" / "keep.txt").read_text() == "mine"
    assert (out / "notes.md").read_text() == "notes" and (out / "run.mcap").exists()
    assert _run(out, "--overwrite", "--repeats", "2") == 0
    assert not (out / "run.mcap").exists() and (out / "run_seed2.mcap").exists()
    assert (out / "validation" / "keep.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]


def test_an_unfinished_cache_entry_is_kept_aside_not_overwritten(tmp_path):
    """A worker killed mid-run leaves a log but no summary.json: the next validation moves that
    attempt to ``<key>.interrupted-<time>`` with its bytes as they were, then simulates the
    entry afresh (robustness rule: a rerun never destroys an earlier result)."""
    from silo.validation import simulate
    from silo_io.scenario_toml import builtin_text

    text = builtin_text("tiny").replace("fill_height_m = 0.20", "fill_height_m = 0.08")
    d = tmp_path / "runs" / "k"
    d.mkdir(parents=True)
    (d / "run.mcap").write_bytes(b"cut short")
    (d / "status.json").write_text('{"phase": "discharge"}')
    assert simulate(text, 1, str(d)) == "simulated"
    kept = sorted((tmp_path / "runs").glob("k.interrupted-*"))
    assert len(kept) == 1 and (kept[0] / "run.mcap").read_bytes() == b"cut short"
    assert (d / "summary.json").exists() and (d / "run.mcap").stat().st_size > 1000
    assert simulate(text, 1, str(d)) == "reused"
    assert len(list((tmp_path / "runs").glob("k.interrupted-*"))) == 1


def test_waiting_for_another_writer_of_a_cache_entry_has_a_limit(tmp_path, monkeypatch):
    """A cache entry held by a live process is waited for at most SILO_CACHE_WAIT_S, then the
    run fails naming the holder (no endless wait on a wedged writer)."""
    from silo.validation import simulate
    from silo_io.scenario_toml import builtin_text

    monkeypatch.setenv("SILO_CACHE_WAIT_S", "0.3")
    d = tmp_path / "runs" / "k"
    t0 = time.monotonic()
    with locked(d), pytest.raises(OutputError, match=r"k: in use by process \d+"):
        simulate(builtin_text("tiny"), 1, str(d))
    assert time.monotonic() - t0 < 10


def test_a_file_is_replaced_whole_or_left_as_it_was(tmp_path, monkeypatch):
    """write_whole (the combined scorecard, the coverage ledger): the new text replaces the
    file, and a write that fails before the rename (a crash, a full disk) leaves the old
    file's content and no half-written file in its place."""
    from pathlib import Path

    from silo.outdir import write_whole

    doc = tmp_path / "validation.md"
    doc.write_text("old\n")
    assert write_whole(doc, "new\n").read_text() == "new\n"

    def fail(self, target):
        raise OSError("disk full")

    monkeypatch.setattr(Path, "replace", fail)
    with pytest.raises(OSError):
        write_whole(doc, "half\n")
    assert doc.read_text() == "new\n"
