"""Bad command lines, and a scorecard cut short."""

from __future__ import annotations

from pathlib import Path

from tests.bad_inputs.case import Case


def _argv(cid: str, argv: list[str], expect: str, status: int = 2) -> Case:
    def make(tmp: Path):
        return [a.replace("{tmp}", str(tmp)) for a in argv]

    return Case(f"cli:{cid}", make, expect, status)


def cli_cases() -> list[Case]:
    return [
        _argv(
            "repeats 0",
            ["run", "tiny", "--repeats", "0", "--out", "{tmp}/o"],
            r"--repeats: expected",
        ),
        _argv(
            "repeats x",
            ["run", "tiny", "--repeats", "x", "--out", "{tmp}/o"],
            r"--repeats: expected a whole number",
        ),
        _argv("seed -1", ["run", "tiny", "--seed", "-1", "--out", "{tmp}/o"], r"--seed: expected"),
        _argv("unknown scenario", ["run", "nosuch", "--out", "{tmp}/o"], r"nosuch"),
        _argv("missing file", ["run", "{tmp}/none.toml", "--out", "{tmp}/o"], r"none\.toml"),
        _argv(
            "lost 1.5",
            ["validate", "tiny", "--lost", "1.5", "--out", "{tmp}/o"],
            r"--lost: expected",
        ),
        _argv(
            "timing sd -1",
            ["validate", "tiny", "--timing-sd", "-1", "--out", "{tmp}/o"],
            r"--timing-sd: expected",
        ),
        _argv(
            "validate repeats 0",
            ["validate", "tiny", "--repeats", "0", "--out", "{tmp}/o"],
            r"--repeats: expected",
        ),
        _argv("unknown command", ["simulate"], r"invalid choice: 'simulate'"),
        _argv("no command", [], r"required: COMMAND"),
        _argv("unknown option", ["run", "--colour", "blue"], r"unrecognized arguments: --colour"),
        _argv("calibrate no file", ["calibrate"], r"required: calibration"),
        _argv("calibrate missing file", ["calibrate", "{tmp}/none.toml"], r"none\.toml"),
        _argv(
            "regime missing log",
            ["regime", "{tmp}/none.mcap", "--out", "{tmp}/o"],
            r"none\.mcap: no such run log",
        ),
        _argv("inspect folder", ["inspect", "{tmp}"], r"no such run log"),
        _argv(
            "out is a file", ["run", "tiny", "--out", __file__, "--quiet"], r"--out .*: is a file"
        ),
        _argv(
            "unwritable out",
            ["run", "tiny", "--out", "/proc/silo-no/o", "--quiet"],
            r"cannot create folder",
        ),
        _argv(
            "regime out unwritable",
            ["regime", __file__, "--out", "/proc/silo-no/o"],
            r"not an MCAP run log",
        ),
        _argv(
            "coverage missing folder",
            ["coverage", "{tmp}/none", "--docs", "{tmp}/v.md"],
            r"none: no such directory; expected a validation output directory",
        ),
        _argv(
            "coverage no scorecards",
            ["coverage", "{tmp}", "--docs", "{tmp}/v.md"],
            r"no scorecard\.json under .*; expected validation output",
        ),
        _argv(
            "validate one scenario, docs missing",
            ["validate", "tiny", "--out", "{tmp}/o", "--docs", "{tmp}/none.md", "--quiet"],
            r"--docs .*none\.md: no combined scorecard there to update",
        ),
        _argv(
            "validate check without docs",
            ["validate", "tiny", "--out", "{tmp}/o", "--check", "--quiet"],
            r"--check: expected one scenario and --docs FILE",
        ),
        Case(
            "cli:coverage cut-short scorecard",
            _cut_scorecard,
            r"scorecard\.json: expected a scorecard",
        ),
    ]


def _cut_scorecard(tmp: Path) -> list[str]:
    """A validation folder whose scorecard.json was cut short (a crash mid-write)."""
    (tmp / "v" / "tiny").mkdir(parents=True)
    (tmp / "v" / "tiny" / "scorecard.json").write_text('{"scenario": "tiny", "aggre')
    return ["coverage", str(tmp / "v"), "--docs", str(tmp / "v.md")]
