"""The ``silo`` command's argument parser (:func:`build_parser`): every subcommand, its
options and their one-line checks. The commands themselves are :mod:`silo.commands`; the
entry point is :mod:`silo.cli`."""

from __future__ import annotations

import argparse


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors on one line (the usage is one ``--help`` away)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _whole_number(minimum: int, what: str):
    """An argparse type: a whole number >= ``minimum``, with a one-line message otherwise."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"expected {what} >= {minimum}, got {v}")
        return v

    return parse


_positive_int = _whole_number(1, "a whole number")
_resamples = _whole_number(0, "a number of resamples")


def _nonnegative_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text}")
    return v


def _fraction(text: str) -> float:
    v = _nonnegative_float(text)
    if v >= 1:
        raise argparse.ArgumentTypeError(f"expected a fraction 0 <= F < 1, got {text}")
    return v


_seed = _whole_number(0, "a seed")


def build_parser() -> argparse.ArgumentParser:
    """The ``silo`` command's parser, every subcommand with its options.

    Returns
    -------
    argparse.ArgumentParser
    """
    p = _Parser(
        prog="silo",
        description="Silo-flow cross-validation testbed: "
        "DEM silo simulations with ground truth, and the thesis's "
        "residence-time inference methods.",
    )
    p.add_argument(
        "--debug",
        action="store_true",
        help="show the traceback of an error instead of its one-line message",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    _add_run_command(sub)
    _add_thesis_command(sub)
    _add_validate_command(sub)
    _add_regime_commands(sub)
    _add_coverage_command(sub)
    sc = sub.add_parser(
        "scenarios",
        help="list the shipped scenarios (--keys: every scenario key)",
        description="List the shipped scenarios, or with --keys print the reference of every "
        "scenario key (type, default, SI unit, limits, meaning; docs/scenario_keys.md).",
    )
    sc.add_argument("--keys", action="store_true", help="print every scenario key, in markdown")
    return p


def _add_run_command(sub) -> None:
    r = sub.add_parser(
        "run",
        help="simulate a scenario and write its MCAP log, residence-time table and summary",
        description="Fill, settle, seed tracers, discharge and log the ground "
        "truth of one scenario. Writes DIR/run.mcap and its overview figure "
        "DIR/run.png (run_seed<N>.mcap/.png per repeat when --repeats > 1), "
        "DIR/residence_times.csv and DIR/summary.json. Every scenario key, with its "
        "unit, default and limits: 'silo scenarios --keys' (docs/scenario_keys.md).",
    )
    r.add_argument(
        "scenario",
        nargs="?",
        default=None,
        help="a scenario TOML file, or the name of a shipped scenario "
        "(see 'silo scenarios'); default: thesis-near-w870",
    )
    r.add_argument(
        "--out",
        default="out",
        metavar="DIR",
        help="output directory, created if needed (default: ./out)",
    )
    r.add_argument(
        "--seed",
        type=_seed,
        default=None,
        metavar="N",
        help="random seed of the (first) run; default: the scenario's [numerics].seed",
    )
    r.add_argument(
        "--repeats",
        type=_positive_int,
        default=1,
        metavar="K",
        help="repeated tests with independent fills, seeds N, N+1, ..., N+K-1, like "
        "the thesis's BDC1-3 (default: 1)",
    )
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument(
        "--force",
        action="store_true",
        help="run even a workload far beyond this machine (see the cost estimate)",
    )
    r.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a --out that already holds a run (refused otherwise)",
    )


def _add_thesis_command(sub) -> None:
    th = sub.add_parser(
        "thesis",
        help="run the analyses on the thesis's own data and write the "
        "report (markdown, figures, JSON)",
        description="Every analysis (chapters 3-8) on the transcribed thesis "
        "tables, each number beside the thesis's. Writes DIR/report.md, its PNG "
        "figures and DIR/report.json.",
    )
    th.add_argument(
        "--out",
        default="out/thesis",
        metavar="DIR",
        help="output directory, created if needed (default: ./out/thesis)",
    )
    th.add_argument(
        "--posterior",
        action="store_true",
        help="also the Bayesian kinematic inversion of BDC1-3 and Test PCB "
        "(emcee, 10-30 min a chain; chains cached in DIR/posterior): DIR/posterior.md, "
        "and the thesis's regime number over the B posterior",
    )
    th.add_argument(
        "--closure",
        nargs="+",
        default=(),
        metavar="VALIDATION_DIR",
        help="the closure test: each method's FCB from BDC1-3 corrected by its error in the "
        "DEM scenarios around the thesis (their `silo validate --out` folders), against "
        "Table 3.6",
    )


def _add_validate_command(sub) -> None:
    v = sub.add_parser(
        "validate",
        help="repeated synthetic experiments of a scenario on Dask, "
        "every method scored against the simulator's truth",
        description="Runs K independent fills of the scenario on a Dask cluster "
        "(finished runs in DIR/runs are reused), builds each synthetic "
        "experiment through the measurement model, runs every method, scores it "
        "against the truth, tries an adaptive template, and writes "
        "DIR/scorecard.md, its figures and DIR/scorecard.json.",
    )
    v.add_argument(
        "scenario",
        nargs="?",
        default=None,
        help="built-in scenario name or TOML file (default: thesis-near-w870)",
    )
    v.add_argument(
        "--repeats",
        type=_positive_int,
        default=2,
        metavar="K",
        help="independent fills, seeds seed, seed+1, ... (default: 2)",
    )
    v.add_argument(
        "--out",
        default="out/validate",
        metavar="DIR",
        help="output directory (default: ./out/validate)",
    )
    v.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a running Dask scheduler (default: a LocalCluster, one worker per core)",
    )
    v.add_argument("--seed", type=_seed, default=None, metavar="N", help="first seed")
    _add_measurement_options(v)
    _add_validate_scope_options(v)
    v.add_argument("--quiet", action="store_true", help="no progress bars")


def _add_measurement_options(v) -> None:
    """The measurement model and the methods' options of ``silo validate``."""
    v.add_argument(
        "--timing-sd",
        type=_nonnegative_float,
        default=0.0,
        metavar="S",
        help="measurement model: Gaussian timing error of each exit [s] (default 0)",
    )
    v.add_argument(
        "--lost",
        type=_fraction,
        default=0.0,
        metavar="F",
        help="measurement model: share of markers lost at random (default 0)",
    )
    v.add_argument(
        "--dead-zone",
        choices=("blank", "end_time"),
        default="blank",
        help="markers left in the silo: blank (default) or recorded at the end",
    )
    v.add_argument("--no-adaptive", action="store_true", help="skip the adaptive seeding")
    v.add_argument(
        "--posterior",
        action="store_true",
        help="also the Bayesian kinematic inversion and its coverage of the truth B(z) and "
        "FCB (an emcee chain a run: minutes each)",
    )
    v.add_argument(
        "--fan-bootstrap",
        type=_resamples,
        default=0,
        metavar="N",
        help="the stream-tube fan's interval by a bootstrap over markers of N refits (0, the "
        "default: linearised at the fit; 100 refits take 1-5 min a run)",
    )


def _add_validate_scope_options(v) -> None:
    """Which scenarios ``silo validate`` runs, and where the combined scorecard goes."""
    v.add_argument(
        "--force",
        action="store_true",
        help="run even a workload far beyond this machine (see the cost estimate)",
    )
    v.add_argument(
        "--all",
        action="store_true",
        help="validate every shipped scenario into DIR/<name>/ and write the "
        "combined scorecard to --docs",
    )
    v.add_argument(
        "--exclude",
        action="append",
        default=[],
        metavar="NAME",
        help="with --all: leave this scenario out (repeatable)",
    )
    v.add_argument(
        "--docs",
        default=None,
        metavar="FILE",
        help="with --all: the combined markdown scorecard to write (e.g. docs/validation.md); "
        "with one scenario: an existing one, whose section, headline and regime-map rows "
        "for that scenario are replaced (or added)",
    )
    v.add_argument(
        "--check",
        action="store_true",
        help="with one scenario and --docs: write nothing, print what the replacement would "
        "change in FILE (the timing line aside) and exit 1 if anything would: whether the "
        "file still says what this code gives on these runs",
    )


def _add_coverage_command(sub) -> None:
    """The parser of coverage."""
    cov = sub.add_parser(
        "coverage",
        help="the coverage ledger: every stated interval against the truth",
        description="Reads every scorecard.json under each DIR (the default validations and "
        "the opt-in ones: --posterior, --fan-bootstrap, the measurement model) and writes "
        "the coverage ledger, one row per scenario, records, method and interval with the "
        "share of the truth inside it, into the --docs file (replacing its ledger section, "
        "or inserting one before the first scenario section), its figure beside it in "
        "validation/coverage_ledger.png. The ledger is cumulative: its rows are kept in "
        "validation/coverage_ledger.json, and a row the scorecards read do not restate (a "
        "validation whose output is gone) stays.",
    )
    cov.add_argument("dirs", nargs="+", metavar="DIR", help="validation output directories")
    cov.add_argument(
        "--docs",
        default="docs/validation.md",
        metavar="FILE",
        help="the markdown file to write the ledger into (default: docs/validation.md)",
    )
    cov.add_argument(
        "--fresh",
        action="store_true",
        help="ignore the stored rows: the ledger of the scorecards read alone",
    )


def _add_regime_commands(sub) -> None:
    """The parsers of calibrate, regime and inspect."""
    c = sub.add_parser(
        "calibrate",
        help="calibrate scenario parameters against the thesis's "
        "flow regime on Dask (optuna; proxy stage, then full runs)",
        description="Reads CALIBRATION.toml (base scenario, parameter ranges, "
        "regime targets, proxy and full stages), searches the proxy stage with "
        "optuna's seeded TPE sampler on a Dask cluster, runs the best points at "
        "full size on several seeds, and writes DIR/calibration.md, "
        "DIR/regime.png, DIR/calibration.json and DIR/best.toml. Finished runs "
        "in DIR/runs are reused: a rerun replays the search from the cache.",
    )
    c.add_argument(
        "calibration",
        help="a calibration TOML file (e.g. scenarios/calibration/model-silo-funnel.toml)",
    )
    c.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="output directory (default: ./out/calibrate/<calibration name>)",
    )
    c.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a running Dask scheduler (default: a LocalCluster, one worker per core)",
    )
    c.add_argument("--quiet", action="store_true", help="no progress bars")
    c.add_argument(
        "--cached-only",
        action="store_true",
        help="simulate nothing: report what the cache in DIR/runs holds, naming "
        "every run that is missing",
    )

    g = sub.add_parser(
        "regime",
        help="measure the flow regime of run logs against the thesis's",
        description="Reads each RUN.mcap's ground truth and writes the regime "
        "table (FCB half-width at the standard heights, effective B, stagnant "
        "share, speed ratios, rate, dead-zone angle, jams) beside the thesis's "
        "(Table 3.6) to DIR/regime.md, with DIR/regime.png and DIR/regime.json.",
    )
    g.add_argument("logs", nargs="+", metavar="RUN.mcap", help="run logs")
    g.add_argument(
        "--out",
        default="out/regime",
        metavar="DIR",
        help="output directory (default: ./out/regime)",
    )

    ins = sub.add_parser(
        "inspect",
        help="a run log's integrity, topics, time span and scenario",
        description="Reads RUN.mcap with every CRC checked and says whether it "
        "is complete, truncated (a killed run: what it reaches) or corrupted "
        "(the byte offset), with message counts per topic, frames, exits and "
        "the scenario it holds. Exit status 1 for a corrupted log or one without a "
        "single message.",
    )
    ins.add_argument("log", metavar="RUN.mcap")
    ins.add_argument("--json", action="store_true", help="print the result as JSON")
