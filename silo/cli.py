"""The ``silo`` command (also ``python -m silo``).

Subcommands
-----------
run        simulate a scenario (default: model-silo-shallow, the calibrated model silo's
           lower half) and write run.mcap,
           residence_times.csv and summary.json
thesis     the analyses on the thesis's own data: report.md, figures, report.json
validate   repeated synthetic experiments on Dask, every method scored against the truth
calibrate  scenario parameters calibrated against the thesis's flow regime (optuna on Dask)
regime     the flow regime of run logs against the thesis's (Table 3.6)
inspect    a run log's integrity (complete, truncated, corrupted), topics and scenario
scenarios  list the shipped scenarios
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import signal
import sys
from pathlib import Path


class CliError(Exception):
    """A bad command line; printed as one line with exit status 2."""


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
        "(see 'silo scenarios'); default: model-silo-shallow",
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
        "(emcee, 10-30 min a chain; chains cached in DIR/posterior): DIR/posterior.md",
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
        help="built-in scenario name or TOML file (default: model-silo-shallow)",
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
        "validation/coverage_ledger.png.",
    )
    cov.add_argument("dirs", nargs="+", metavar="DIR", help="validation output directories")
    cov.add_argument(
        "--docs",
        default="docs/validation.md",
        metavar="FILE",
        help="the markdown file to write the ledger into (default: docs/validation.md)",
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


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; user-side failures are one line on stderr and a non-zero status
    (``--debug`` shows the traceback instead).

    Parameters
    ----------
    argv : the arguments (None: ``sys.argv[1:]``)

    Returns
    -------
    int
        the exit status
    """
    args = build_parser().parse_args(argv)
    try:
        return _dispatch(args)
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("silo: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into head: nothing to say
        return 141
    except OSError as exc:  # unreadable, unwritable, a file for a folder ...
        if args.debug:
            raise
        where = exc.filename or "?"
        print(f"silo: error: {where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except UnicodeDecodeError as exc:
        if args.debug:
            raise
        print(
            f"silo: error: a file is not UTF-8 text (byte {exc.start}: {exc.reason})",
            file=sys.stderr,
        )
        return 2


def _dispatch(args) -> int:
    try:
        if args.command == "run":
            return cmd_run(args)
        if args.command == "scenarios":
            return cmd_scenarios(args.keys)
        if args.command == "thesis":
            from analysis.report.thesis import run_thesis_report

            print(f"wrote {run_thesis_report(args.out)}")
            if args.posterior:
                from analysis.report.posterior import write_posterior_report

                print(
                    f"wrote {write_posterior_report(args.out, progress=sys.stderr.isatty() or 'log')}"
                )
            return 0
        if args.command == "validate":
            return cmd_validate(args)
        if args.command == "calibrate":
            return cmd_calibrate(args)
        if args.command == "regime":
            return cmd_regime(args)
        if args.command == "inspect":
            return cmd_inspect(args)
        if args.command == "coverage":
            return cmd_coverage(args)
    except CliError as exc:
        print(f"silo: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # the user-side failures named in one line
        from silo.outdir import OutputError
        from silo.validation import SchedulerError
        from silo_io.run_log import RunLogError

        if isinstance(exc, (SchedulerError, RunLogError, OutputError)) and not args.debug:
            print(f"silo: error: {exc}", file=sys.stderr)
            return 2
        raise
    return 0


def cmd_validate(args) -> int:
    """``silo validate``.

    Parameters
    ----------
    args : the subcommand's parsed arguments (:func:`build_parser`)

    Returns
    -------
    int
        the exit status
    """
    from analysis.validation.synthetic import MeasurementModel
    from silo.validation import validate
    from silo_io.scenario import DEFAULT_SCENARIO, ScenarioError, builtin_names, load_scenario

    if args.docs and not args.all and not Path(args.docs).exists():
        # said before the validation, not after its minutes
        raise CliError(
            f"--docs {args.docs}: no combined scorecard there to update (one scenario's "
            f"validation replaces its section of an existing file; write one with --all)"
        )
    model = MeasurementModel(args.timing_sd, args.lost, args.dead_zone)
    names = (
        [n for n in builtin_names() if n not in args.exclude]
        if args.all
        else [args.scenario or DEFAULT_SCENARIO]
    )
    for name in names:
        try:
            scen = load_scenario(name)
        except ScenarioError as exc:
            raise CliError(str(exc)) from None
        check_cost(scen, args.force, args.repeats, args.quiet)
    out = Path(args.out)
    reports = []
    signal.signal(signal.SIGTERM, _sigterm)
    failed = []
    try:
        for name in names:
            dest = out / Path(name).stem if args.all else out
            try:
                path = validate(
                    name,
                    args.repeats,
                    dest,
                    scheduler=args.scheduler,
                    measurement=model,
                    seed0=args.seed,
                    quiet=args.quiet,
                    adaptive=not args.no_adaptive,
                    posterior=args.posterior,
                    fan_bootstrap=args.fan_bootstrap,
                )
            except Exception as exc:  # one scenario's failure must not lose the others
                if not args.all:
                    raise
                failed.append((name, f"{type(exc).__name__}: {exc}"))
                print(f"{name}: FAILED ({type(exc).__name__}: {exc})", file=sys.stderr)
                continue
            reports.append(path)
            print(f"{name}: wrote {path}")
    except KeyboardInterrupt:
        print(
            f"silo: interrupted; finished runs in {out} are reused by the next `silo validate`",
            file=sys.stderr,
        )
        return 130
    if args.docs:
        _validation_docs(args, out, reports, failed)
    return 1 if failed else 0


def _validation_docs(args, out: Path, reports: list, failed: list) -> None:
    """``silo validate --docs``: the combined scorecard written (``--all``) or one scenario's
    part of it replaced."""
    from silo.validation_docs import update_docs, write_docs

    if not args.all:
        print(f"updated {update_docs(reports[0], Path(args.docs))}")
        return
    # an excluded scenario keeps the scorecard its own last validation left in DIR/<name>/
    kept = [out / n / "scorecard.md" for n in args.exclude if (out / n / "scorecard.md").exists()]
    missing = [n for n in args.exclude if not (out / n / "scorecard.md").exists()]
    print(f"wrote {write_docs(reports, Path(args.docs), failed, missing, kept)}")


def cmd_calibrate(args) -> int:
    """``silo calibrate``.

    Parameters
    ----------
    args : the subcommand's parsed arguments (:func:`build_parser`)

    Returns
    -------
    int
        the exit status
    """
    from silo.calibration import CalibrationError, calibrate
    from silo.calibration_spec import load_calibration
    from silo_io.scenario import ScenarioError

    try:
        cal = load_calibration(args.calibration)
    except ScenarioError as exc:
        raise CliError(str(exc)) from None
    from silo.outdir import slug

    out = Path(args.out or f"out/calibrate/{slug(cal.name)}")
    signal.signal(signal.SIGTERM, _sigterm)
    try:
        path = calibrate(
            args.calibration,
            out,
            scheduler=args.scheduler,
            quiet=args.quiet,
            cached_only=args.cached_only,
        )
    except (ScenarioError, CalibrationError) as exc:
        raise CliError(str(exc)) from None
    except KeyboardInterrupt:
        print(
            f"silo: interrupted; finished runs in {out}/runs are reused by the next "
            f"`silo calibrate`",
            file=sys.stderr,
        )
        return 130
    print(f"wrote {path}")
    return 0


def cmd_regime(args) -> int:
    """``silo regime``.

    Parameters
    ----------
    args : the subcommand's parsed arguments (:func:`build_parser`)

    Returns
    -------
    int
        the exit status
    """
    from analysis.report.regime import regime_figure, regime_table
    from analysis.validation.regime import measure_regime
    from silo_io.mcap_contract import jsonable
    from silo_io.run_log import read_run

    regimes = []
    for p in args.logs:
        if not Path(p).is_file():
            raise CliError(f"{p}: no such run log")
        log = read_run(p, particles=False, fields=True)
        if not log.fields:
            raise CliError(f"{p}: no /truth/fields frames; expected a silo run log")
        regimes.append(measure_regime(log))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    lines = (
        ["# Flow regime against the thesis's", ""]
        + regime_table(regimes)
        + ["", "![regime](regime.png)", ""]
    )
    (out / "regime.md").write_text("\n".join(lines) + "\n")
    regime_figure(regimes, out / "regime.png")
    (out / "regime.json").write_text(json.dumps(jsonable([r.to_dict() for r in regimes]), indent=1))
    print("\n".join(lines[2:-2]))
    print(f"wrote {out}/regime.md, {out}/regime.png, {out}/regime.json")
    return 0


def cmd_coverage(args) -> int:
    """``silo coverage``.

    Parameters
    ----------
    args : the subcommand's parsed arguments (:func:`build_parser`)

    Returns
    -------
    int
        the exit status
    """
    from analysis.report.coverage import ledger, ledger_section, replace_section
    from silo.outdir import write_whole

    cards = []
    for d in args.dirs:
        if not Path(d).is_dir():
            raise CliError(f"{d}: no such directory; expected a validation output directory")
        cards += sorted(Path(d).rglob("scorecard.json"))
    doc = Path(args.docs)
    try:
        rows = ledger(cards)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    section = ledger_section(rows, doc.parent / "validation" / "coverage_ledger.png", doc)
    if not section:
        raise CliError(f"no scorecard.json with a scored interval under {' '.join(args.dirs)}")
    text = replace_section(doc.read_text() if doc.exists() else "", section)
    write_whole(doc, text)  # whole or not at all: an interrupted write leaves the old file
    print(f"wrote {doc}: the coverage ledger, {len(rows)} rows from {len(cards)} scorecards")
    return 0


def cmd_inspect(args) -> int:
    """``silo inspect``.

    Parameters
    ----------
    args : the subcommand's parsed arguments (:func:`build_parser`)

    Returns
    -------
    int
        the exit status
    """
    from silo_io.run_log import inspect_run

    if not Path(args.log).is_file():
        raise CliError(f"{args.log}: no such run log")
    info = inspect_run(args.log)
    if args.json:
        print(json.dumps(dataclasses.asdict(info), indent=1))
    elif info.integrity in ("corrupted", "empty"):
        print(f"{info.file}: {info.integrity.upper()}: {info.error}")
    else:
        print(
            f"{info.file}: {info.integrity}"
            + ("" if info.complete else f" (reaches t = {info.reached_t_s:.2f} s)")
            + f"; scenario {info.scenario}, seed {info.seed}; {info.frames} frames, "
            f"{info.exits} exits, summary {'yes' if info.summary else 'no'}"
        )
        for topic, n in info.messages.items():
            print(f"  {topic:22s} {n:7d} messages")
    return 1 if info.integrity in ("corrupted", "empty") else 0


def cmd_scenarios(keys: bool = False) -> int:
    """``silo scenarios``: the shipped scenarios, or with ``keys`` the reference of every key.

    Parameters
    ----------
    keys : print the key reference (``docs/scenario_keys.md``) instead

    Returns
    -------
    int
        the exit status
    """
    from silo_io.scenario import builtin_names, load_builtin, scenario_key_reference

    if keys:
        print(scenario_key_reference())
        return 0
    for name in builtin_names():
        print(f"{name:28s} {load_builtin(name).description}")
    return 0


def _sigterm(signum, frame):
    raise KeyboardInterrupt


def cmd_run(args) -> int:
    """``silo run``.

    Parameters
    ----------
    args : the subcommand's parsed arguments (:func:`build_parser`)

    Returns
    -------
    int
        the exit status
    """
    from silo.outdir import InterruptedRun, OutputError, staged
    from silo_io.scenario import DEFAULT_SCENARIO, ScenarioError, builtin_text, load_scenario

    name = args.scenario or DEFAULT_SCENARIO
    try:
        scenario = load_scenario(name)
    except ScenarioError as exc:
        raise CliError(str(exc)) from None
    path = Path(name)
    text = path.read_text() if path.is_file() else builtin_text(name)
    out = Path(args.out)
    seed0 = scenario.numerics.seed if args.seed is None else args.seed
    check_cost(scenario, args.force, args.repeats, args.quiet)
    signal.signal(signal.SIGTERM, _sigterm)  # a terminated run closes its log cleanly
    try:
        with staged(out, overwrite=args.overwrite) as stage:
            summaries = _run_repeats(scenario, text, stage, seed0, args.repeats, args.quiet)
    except OutputError as exc:
        raise CliError(str(exc)) from None
    except InterruptedRun as exc:
        if isinstance(exc.cause, KeyboardInterrupt):
            print(
                f"silo: interrupted; {out} is as it was, this run's files (every frame and "
                f"exit logged so far) are in {exc.kept}",
                file=sys.stderr,
            )
            return 130
        print(
            f"silo: error: {type(exc.cause).__name__}: {exc.cause}; {out} is as it was, "
            f"this run's files are in {exc.kept}",
            file=sys.stderr,
        )
        return 1
    s = summaries[-1]
    print(
        f"{scenario.name}: {s.particles_discharged} of {s.particles_filled} particles "
        f"discharged in {s.discharge_time_s:.1f} s simulated "
        f"({s.discharge_rate_particles_per_s:.0f} /s), repose {s.angle_of_repose_deg:.1f} deg, "
        f"wall time {s.wall_time_s:.0f} s"
    )
    files = ", ".join(f"{out}/{name}" for x in summaries for name in (x.mcap, x.figure))
    print(f"wrote {out}/summary.json, {out}/residence_times.csv, {files}")
    return 0


def check_cost(scenario, force: bool, repeats: int = 1, quiet: bool = False) -> None:
    """Print the run's cost estimate (unless ``quiet``); refuse one far beyond the machine unless
    ``force``.

    Parameters
    ----------
    scenario : the scenario
    force : run it anyway
    repeats : the runs it will make
    quiet : print nothing

    Raises
    ------
    CliError
        the one-line reason (:func:`dem.cost.refusal`)
    """
    from dem.cost import estimate, refusal
    from silo_io.scenario import default_scenario

    cost = estimate(scenario)
    if not quiet:
        print(
            f"{scenario.name}: {cost.line()}" + (f", x {repeats} runs" if repeats > 1 else ""),
            file=sys.stderr,
        )
    why = refusal(cost, estimate(default_scenario()), scenario.numerics.time_step_s)
    if why and not force:
        raise CliError(
            f"{scenario.source or scenario.name}: refused: {why} (--force runs it anyway)"
        )


def _run_repeats(scenario, text: str, stage: Path, seed0: int, repeats: int, quiet: bool) -> list:
    """Every repeat into the staging folder, the table and summary rewritten after each."""
    from analysis.report.run_figures import plot_run
    from dem.simulation import Simulation
    from silo_io.residence_table import ResidenceTable, write_table
    from silo_io.summary import RepeatsSummary

    summaries, tables = [], []
    for k in range(repeats):
        seed = seed0 + k
        mcap_path = stage / ("run.mcap" if repeats == 1 else f"run_seed{seed}.mcap")
        result = Simulation(scenario.with_seed(seed), progress=not quiet).run(
            mcap_path, scenario_text=text
        )
        figure = Path(plot_run(mcap_path, mcap_path.with_suffix(".png"))).name
        summaries.append(result.summary.replace(mcap=mcap_path.name, figure=figure))
        tables.append(result.table)
        write_table(ResidenceTable.concat(tables), stage / "residence_times.csv")
        RepeatsSummary(scenario.name, tuple(summaries)).write(stage / "summary.json")
    return summaries


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
