"""The ``silo`` subcommands (``cmd_*``: parsed arguments in, an exit status out) and the
checks they share; the parser is :mod:`silo.cli_parser`, the entry point :mod:`silo.cli`."""

from __future__ import annotations

import dataclasses
import json
import signal
import sys
from pathlib import Path


class CliError(Exception):
    """A bad command line; printed as one line with exit status 2."""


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
    from silo_io.scenario_toml import DEFAULT_SCENARIO, ScenarioError, builtin_names, load_scenario

    if args.check and (args.all or not args.docs):
        raise CliError(
            "--check: expected one scenario and --docs FILE (the combined scorecard to "
            "compare its section with)"
        )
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
        if args.check:
            return _check_docs(reports[0], Path(args.docs))
        _validation_docs(args, out, reports, failed)
    return 1 if failed else 0


def _check_docs(report: Path, docs: Path) -> int:
    """``silo validate NAME --docs FILE --check``: the differences printed, 1 if any."""
    from silo.validation_docs import check_docs

    diff = check_docs(report, docs)
    for line in diff:
        print(line)
    changed = sum(1 for x in diff[2:] if x[:1] in "+-")  # after the two file lines
    if changed:
        print(f"{docs}: {changed} line(s) differ from {report} (nothing written)")
        return 1
    print(f"{docs}: its part for this scenario is what {report} says (the timing line aside)")
    return 0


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
    from silo_io.scenario_toml import ScenarioError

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
    from analysis.report.coverage import replace_section
    from silo.outdir import write_whole
    from silo.validation_docs import ledger_part, ledger_store

    cards = []
    for d in args.dirs:
        if not Path(d).is_dir():
            raise CliError(f"{d}: no such directory; expected a validation output directory")
        cards += sorted(Path(d).rglob("scorecard.json"))
    if not cards:
        raise CliError(f"no scorecard.json under {' '.join(args.dirs)}; expected validation output")
    doc = Path(args.docs)
    try:
        rows, section = ledger_part(cards, doc, fresh=args.fresh)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if not section:
        raise CliError(f"no scorecard.json with a scored interval under {' '.join(args.dirs)}")
    text = replace_section(doc.read_text() if doc.exists() else "", section)
    write_whole(doc, text)  # whole or not at all: an interrupted write leaves the old file
    store = "none (--fresh)" if args.fresh else ledger_store(doc)
    print(
        f"wrote {doc}: the coverage ledger, {len(rows)} rows from {len(cards)} scorecards "
        f"over the stored rows ({store})"
    )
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
    from silo_io.scenario import scenario_key_reference
    from silo_io.scenario_toml import builtin_names, load_builtin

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
    from silo_io.scenario_toml import DEFAULT_SCENARIO, ScenarioError, builtin_text, load_scenario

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
    from silo_io.scenario_toml import default_scenario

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
