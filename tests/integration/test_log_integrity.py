"""Run-log integrity (issue 12 item 2): random corruption is never read back as a complete
log with other data; truncation keeps what was flushed; a non-MCAP file is one line."""

import numpy as np
import pytest

from silo_io.run_log import RunLogError, inspect_run, read_run


def _content(log):
    """Everything the analyses read of a log (particles and fields by count and a checksum)."""
    return (
        log.scenario,
        log.seed,
        log.scenario_toml,
        log.geometry,
        log.tracers,
        {k: np.asarray(v).tolist() for k, v in log.exits.items()},
        log.discharge,
        log.surface,
        log.fcb,
        log.dilation,
        log.summary and log.summary.to_dict(),  # NaN as null: comparable
        [float(np.nansum(f["vz"])) for f in log.fields],
        [float(np.sum(p["x_m"])) for p in log.particles],
    )


def test_random_corruption_never_reads_as_a_complete_log_with_other_data(tiny_run, tmp_path):
    out, _ = tiny_run
    data = (out / "run.mcap").read_bytes()
    truth = _content(read_run(out / "run.mcap"))
    rng = np.random.default_rng(2026)
    detected = same = 0
    trials = 120
    for k in range(trials):
        buf = bytearray(data)
        at = int(rng.integers(0, len(buf) - 4))
        buf[at : at + 4] = rng.integers(0, 256, 4, dtype=np.uint8).tobytes()
        if bytes(buf) == data:
            continue
        path = tmp_path / f"c{k}.mcap"
        path.write_bytes(bytes(buf))
        try:
            log = read_run(path)
        except RunLogError as exc:
            msg = str(exc)
            assert "\n" not in msg and str(path) in msg and "byte" in msg
            detected += 1
            continue
        # read without an error: only allowed if nothing the analyses use changed (damage
        # in the summary index after the data section, which the reader does not use)
        assert _content(log) == truth, f"corruption at byte {at} read back as other data"
        same += 1
    print(f"corruption trials: {trials}, detected {detected}, harmless {same}")
    assert detected + same >= trials - 2
    assert detected >= 0.8 * trials, (detected, same)


def test_a_closed_log_cut_short_reads_as_truncated(tiny_run, tmp_path):
    out, _ = tiny_run
    data = (out / "run.mcap").read_bytes()
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[: len(data) // 2])
    log = read_run(path, particles=False, fields=False)
    assert not log.complete and log.integrity == "truncated" and log.summary is None
    assert (
        0 < log.reached_t_s < read_run(out / "run.mcap", particles=False, fields=False).reached_t_s
    )
    info = inspect_run(path)
    assert info.integrity == "truncated" and info.frames > 0


def test_not_an_mcap_file_is_one_line(tmp_path):
    path = tmp_path / "notes.mcap"
    path.write_text("this is not a run log\n" * 20)
    with pytest.raises(RunLogError, match=r"notes\.mcap: not an MCAP run log \(bad magic"):
        read_run(path)
    assert inspect_run(path).integrity == "corrupted"


def test_silo_inspect_reports_and_flags_corruption(tiny_run, tmp_path, capsys):
    import json

    from silo.cli import main

    out, _ = tiny_run
    assert main(["inspect", str(out / "run.mcap"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    log = read_run(out / "run.mcap", particles=False, fields=False)
    assert info["integrity"] == "complete" and info["scenario"] == "tiny"
    assert info["exits"] == len(log.exits["id"]) and info["frames"] == len(log.discharge)
    bad = tmp_path / "bad.mcap"
    data = bytearray((out / "run.mcap").read_bytes())
    data[len(data) // 3 : len(data) // 3 + 4] = b"\xff\x00\xff\x00"
    bad.write_bytes(bytes(data))
    assert main(["inspect", str(bad)]) == 1
    assert "CORRUPTED" in capsys.readouterr().out
