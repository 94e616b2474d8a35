"""CLI arguments: bad values get a one-line error naming the option; --help explains all."""

import pytest

from silo.cli import build_parser, main


@pytest.mark.parametrize("argv,expect", [
    (["run", "--repeats", "0"], "argument --repeats: expected a whole number >= 1, got 0"),
    (["run", "--repeats", "two"], "argument --repeats: expected a whole number, got 'two'"),
    (["run", "--seed", "-3"], "argument --seed: expected a seed >= 0, got -3"),
])
def test_bad_arguments(argv, expect, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert expect in capsys.readouterr().err


def test_bad_scenario_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[scenario]\nname = "x"\n[geometry]\nwidth_mm = 300\n')
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "[geometry].width_mm" in err


def test_help_explains_every_option():
    text = build_parser()._subparsers._group_actions[0].choices["run"].format_help()
    for opt in ("--out", "--seed", "--repeats", "--quiet", "scenario"):
        assert opt in text
