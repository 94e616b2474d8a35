"""Progress off a terminal (issue 12 item 7): short periodic lines, not bar redraws."""

import io
import sys

from dem.progress import LineReporter, Progress


def test_line_reporter_prints_at_most_once_a_period(monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    line = LineReporter(period_s=3600)
    assert line("first") and not line("second") and line("forced", force=True)
    assert err.getvalue().splitlines() == ["first", "forced"]


def test_progress_off_a_terminal_writes_lines_not_bars(monkeypatch):
    err = io.StringIO()  # not a TTY
    monkeypatch.setattr(sys, "stderr", err)
    with Progress(True, "x") as p:
        for k in range(500):
            p.discharge(k * 0.01, 500 - k, k, 500)
    lines = err.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith("x discharge: t=0.0 s, 0/500 out")
    assert "\r" not in err.getvalue()


def test_an_unreachable_scheduler_is_one_line_within_the_timeout(monkeypatch, capsys):
    """A refused address (nothing listens on port 1 of loopback) fails in about the timeout."""
    import time

    from silo.cli import main

    monkeypatch.setenv("SILO_SCHEDULER_TIMEOUT_S", "2")
    t0 = time.monotonic()
    assert (
        main(
            [
                "validate",
                "tiny",
                "--scheduler",
                "tcp://127.0.0.1:1",
                "--quiet",
                "--out",
                "/tmp/silo-unreachable",
            ]
        )
        == 2
    )
    assert time.monotonic() - t0 < 15
    err = capsys.readouterr().err.strip()
    assert err.startswith("silo: error: --scheduler tcp://127.0.0.1:1: no Dask scheduler")
    assert "\n" not in err


def test_the_workers_are_given_absolute_run_directories(tmp_path, monkeypatch):
    """A scheduler's workers run in their own working directory: a relative ``--out`` must
    reach them absolute, or each worker simulates the runs again under its own folder instead
    of reusing the cache (found in session 10: three cached validations re-simulated)."""
    from pathlib import Path

    import pytest

    import silo.validation as v

    seen = []

    class Stop(Exception):
        pass

    class Client:
        def submit(self, fn, *args, **kw):
            seen.append(args)
            raise Stop

        def close(self):
            pass

    monkeypatch.setattr(v, "client_for", lambda scheduler: (Client(), None))
    monkeypatch.chdir(tmp_path)
    with pytest.raises(Stop):
        v.validate("tiny", 1, Path("rel/out"), scheduler="tcp://elsewhere:8786", quiet=True)
    run_dir = Path(seen[0][2])  # simulate(scenario_text, seed, run_dir)
    assert run_dir.is_absolute() and run_dir.parent == tmp_path / "rel" / "out" / "runs"


def test_a_worker_running_older_code_is_refused_in_one_line(tmp_path, capsys):
    """A long-lived --scheduler whose worker loaded the project's code before a change is
    refused before any run, in one line, instead of a deserialisation traceback mid-validation
    (seen in session 12). The worker's CODE_VERSION is made to differ; a fresh one passes."""
    from distributed import Client, LocalCluster

    from silo.cli import main

    out = ["--quiet", "--no-adaptive", "--repeats", "1", "--out", str(tmp_path / "out")]
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        with Client(addr) as c:
            from silo.validation_runs import CODE_VERSION, code_version

            assert set(c.run(code_version).values()) == {CODE_VERSION}
            c.run(_pretend_older_code)
        assert main(["validate", "tiny", "--scheduler", addr] + out) == 2
    err = capsys.readouterr().err.strip()
    assert "runs other code than this command" in err and "restart the workers" in err
    assert "\n" not in err and not (tmp_path / "out" / "runs").exists()


def _pretend_older_code():
    import silo.validation_runs as runs

    runs.CODE_VERSION = "loaded-before-a-change"
