"""One line for every user error (issue 12 item 5): each case exits non-zero with a single
line on stderr naming the file or key; --debug shows the traceback instead."""

import pytest

from silo.cli import main


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


def test_binary_scenario_file(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00")
    assert main(["run", str(f), "--out", str(tmp_path / "o")]) == 2
    assert (
        _one_line(capsys)
        == f"silo: error: {f}: not a UTF-8 text file (byte 0); expected a scenario TOML"
    )


def test_a_folder_given_as_scenario(tmp_path, capsys):
    assert main(["run", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "cannot read scenario file (Is a directory)" in _one_line(capsys)


def test_unwritable_out(capsys):
    assert main(["run", "tiny", "--out", "/proc/silo-cannot-write/o", "--quiet"]) == 2
    assert _one_line(capsys).startswith(
        "silo: error: --out /proc/silo-cannot-write/o: cannot create folder"
    )


def test_not_a_run_log(tmp_path, capsys):
    f = tmp_path / "x.mcap"
    f.write_text("hello")
    assert main(["regime", str(f), "--out", str(tmp_path / "o")]) == 2
    assert _one_line(capsys) == f"silo: error: {f}: not an MCAP run log (bad magic bytes at byte 0)"


def test_calibration_file_that_is_binary(tmp_path, capsys):
    f = tmp_path / "c.toml"
    f.write_bytes(b"\xff\xfe\xfa")
    assert main(["calibrate", str(f), "--out", str(tmp_path / "o")]) == 2
    assert _one_line(capsys).startswith(f"silo: error: {f}: cannot read calibration file")


def test_debug_shows_the_traceback(tmp_path):
    f = tmp_path / "x.mcap"
    f.write_text("hello")
    from silo_io.run_log import RunLogError

    with pytest.raises(RunLogError):
        main(["--debug", "regime", str(f), "--out", str(tmp_path / "o")])
