"""Kill tests (issue 12 items 5 and 8): Ctrl-C, SIGTERM and SIGKILL in start-up, fill,
discharge and figure drawing leave --out as it was and every log readable; two runs or two
validations into one --out are refused while the first holds it."""

import signal
import subprocess
import sys
import time

import pytest

from silo.cli import main
from silo.outdir import locked
from silo_io.run_log import inspect_run, read_run


def _run(out, *extra):
    return main(["run", "tiny", "--out", str(out), "--quiet", *extra])


@pytest.fixture(scope="module")
def earlier(tmp_path_factory):
    """A finished run, copied per test."""
    out = tmp_path_factory.mktemp("earlier") / "r"
    assert _run(out) == 0
    return out


def _copy(earlier, tmp_path):
    import shutil

    out = tmp_path / "r"
    shutil.copytree(earlier, out)
    return out, {p.name: p.read_bytes() for p in out.iterdir()}


def _interrupt_at(monkeypatch, target: str, attr: str, after_calls: int = 1):
    """Make ``target.attr`` raise KeyboardInterrupt (Ctrl-C) on its ``after_calls``-th call;
    ``target`` is a module or ``module.Class`` (a plain function set on a class is a method:
    it receives ``self`` among its arguments)."""
    import importlib

    mod_name, _, last = target.rpartition(".")
    owner = (
        getattr(importlib.import_module(mod_name), last)
        if last[0].isupper()
        else importlib.import_module(target)
    )
    real = getattr(owner, attr)
    calls = {"n": 0}

    def wrapper(*a, **kw):
        calls["n"] += 1
        if calls["n"] >= after_calls:
            raise KeyboardInterrupt
        return real(*a, **kw)

    monkeypatch.setattr(owner, attr, wrapper)


@pytest.mark.parametrize(
    "phase, target, attr, calls",
    [
        ("start-up", "silo_io.scenario_toml", "load_scenario", 1),
        ("fill", "dem.simulation.Simulation", "_damp_spin", 300),
        ("figure", "analysis.report.run_figures", "plot_run", 1),
    ],
)
def test_ctrl_c_in_each_phase_leaves_out_as_it_was(
    phase, target, attr, calls, earlier, tmp_path, monkeypatch, capsys
):
    out, before = _copy(earlier, tmp_path)
    _interrupt_at(monkeypatch, target, attr, calls)
    assert _run(out, "--overwrite", "--seed", "7") == 130
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("silo: interrupted"), err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    kept = sorted(tmp_path.glob("r.interrupted-*"))
    if phase == "start-up":
        assert kept == []  # nothing was started
        return
    assert len(kept) == 1 and str(kept[0]) in err
    info = inspect_run(kept[0] / "run.mcap")
    # the file is whole (closed on the way out); in the fill it holds the scenario and no
    # frame, in the figure phase the finished run with its summary
    assert info.integrity == "complete" and info.seed == 7
    if phase == "fill":
        assert info.frames == 0 and not info.summary
    else:
        assert info.frames > 0 and info.summary


def _sigint_default():
    """Ctrl-C back to its default in the child: a test run from a background job inherits
    SIGINT ignored (POSIX, asynchronous commands), and Python then installs no handler."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(out, *extra, scenario="tiny"):
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "silo",
            "run",
            scenario,
            "--out",
            str(out),
            "--quiet",
            "--overwrite",
            "--seed",
            "5",
            *extra,
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        preexec_fn=_sigint_default,
    )


def _wait_for_discharge(proc, stage, size=200_000, timeout_s=300):
    """Until the run's log holds ``size`` bytes (frames of the discharge). A loaded machine
    is slower, not different: the signal must not go out during the fill instead, so the
    wait asserts the size, not only that the log exists."""
    deadline = time.time() + timeout_s
    while time.time() < deadline and not (stage.exists() and stage.stat().st_size > size):
        assert proc.poll() is None, "the run ended before its discharge"
        time.sleep(0.05)
    assert stage.exists() and stage.stat().st_size > size, "the run never reached its discharge"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_ctrl_c_or_sigterm_in_discharge_keeps_out_and_the_runs_own_log(sig, earlier, tmp_path):
    """A real signal to a running `silo run`: exit 130, --out as it was, and the run's own
    log (every frame so far, closed cleanly) under ``r.interrupted-<time>``."""
    out, before = _copy(earlier, tmp_path)
    proc = _start(out)
    _wait_for_discharge(proc, tmp_path / f".r.partial-{proc.pid}" / "run.mcap")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and b"interrupted" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    kept = next(tmp_path.glob("r.interrupted-*"))
    assert str(kept).encode() in err
    log = read_run(kept / "run.mcap", fields=False)
    assert log.seed == 5 and len(log.particles) > 0


def test_sigkill_in_discharge_leaves_out_as_it_was_and_a_truncated_readable_log(earlier, tmp_path):
    """SIGKILL runs no handler: the staging folder stays hidden beside --out, its log reads
    as truncated (everything up to the last whole chunk), and the next run into --out works."""
    out, before = _copy(earlier, tmp_path)
    proc = _start(out)
    stage = tmp_path / f".r.partial-{proc.pid}"
    _wait_for_discharge(proc, stage / "run.mcap", size=400_000)
    proc.kill()
    proc.wait(timeout=30)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    info = inspect_run(stage / "run.mcap")
    assert info.integrity == "truncated" and info.frames > 0 and info.seed == 5
    assert _run(out, "--overwrite", "--seed", "2") == 0  # the stale lock is taken over
    assert read_run(out / "run.mcap", fields=False).seed == 2


def test_two_runs_into_one_out_the_second_is_refused_while_the_first_holds_it(tmp_path, capsys):
    out = tmp_path / "r"
    with locked(out):  # what a running `silo run --out r` holds
        assert _run(out) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "r: in use by process" in err


@pytest.mark.parametrize(
    "argv",
    [
        ["validate", "tiny", "--repeats", "1", "--quiet"],
        ["calibrate", "tests/data/calibration-tiny.toml", "--quiet"],
    ],
)
def test_two_validations_or_calibrations_into_one_out_the_second_is_refused(argv, tmp_path, capsys):
    out = tmp_path / "v"
    with locked(out):
        assert main(argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "v: in use by process" in err
    assert not out.exists() or not any(out.iterdir())


def test_settling_that_hits_its_limit_says_so(tmp_path, capsys):
    assert main(["run", "tiny", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    capsys.readouterr()
    from silo.calibration import apply_overrides
    from silo_io.scenario_toml import builtin_text

    f = tmp_path / "s.toml"
    f.write_text(
        apply_overrides(
            builtin_text("tiny"),
            [("filling.settle_time_limit_s", 0.05), ("discharge.time_limit_s", 0.5)],
        )
    )
    assert main(["run", str(f), "--out", str(tmp_path / "o2"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert (
        "warning: settling stopped at its time limit ([filling].settle_time_limit_s = 0.05 s)"
        in err
    )
    import json

    assert (
        json.loads((tmp_path / "o2" / "summary.json").read_text())["repeats"][0]["settled"] is False
    )


def test_sigkill_in_the_fill_leaves_out_as_it_was_and_a_log_that_says_it_is_truncated(
    earlier, tmp_path
):
    """Killed before a single frame: --out untouched, the hidden staging log holds the
    scenario and reads as truncated (or, killed before the header was flushed, as empty),
    never as a finished run; the next run into --out works."""
    from silo.calibration import apply_overrides
    from silo_io.scenario_toml import builtin_text

    out, before = _copy(earlier, tmp_path)
    # settling that never meets its speed runs to its 6 s limit: the kill lands inside the
    # fill however late a loaded machine lets this process see the log appear
    slow = tmp_path / "slow-fill.toml"
    slow.write_text(apply_overrides(builtin_text("tiny"), [("filling.settle_speed_m_per_s", 1e-9)]))
    proc = _start(out, scenario=str(slow))
    stage = tmp_path / f".r.partial-{proc.pid}" / "run.mcap"
    deadline = time.time() + 60
    while time.time() < deadline and not stage.exists():
        time.sleep(0.01)
    time.sleep(0.3)  # inside the fill (at least 6 s)
    proc.kill()
    proc.wait(timeout=30)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    info = inspect_run(stage)
    assert info.integrity in ("truncated", "empty"), info
    assert not info.summary and not info.frames
    assert _run(out, "--overwrite", "--seed", "3") == 0
