"""The ``silo`` command (also ``python -m silo``).

Subcommands
-----------
run        simulate a scenario (default: thesis-near-w870, the calibrated material at the
           thesis's place on the regime map) and write run.mcap,
           residence_times.csv and summary.json
thesis     the analyses on the thesis's own data: report.md, figures, report.json
validate   repeated synthetic experiments on Dask, every method scored against the truth
calibrate  scenario parameters calibrated against the thesis's flow regime (optuna on Dask)
regime     the flow regime of run logs against the thesis's (Table 3.6)
inspect    a run log's integrity (complete, truncated, corrupted), topics and scenario
scenarios  list the shipped scenarios
"""

from __future__ import annotations

import sys

from silo.cli_parser import build_parser
from silo.commands import (
    CliError,
    cmd_calibrate,
    cmd_coverage,
    cmd_inspect,
    cmd_regime,
    cmd_run,
    cmd_scenarios,
    cmd_validate,
)

__all__ = ["CliError", "build_parser", "main"]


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
            from analysis.report.closure import load_scorecards
            from analysis.report.thesis import run_thesis_report

            try:
                load_scorecards(args.closure)  # named in one line before the work starts
            except ValueError as exc:
                raise CliError(str(exc)) from None
            progress = sys.stderr.isatty() or "log"
            print(f"wrote {run_thesis_report(args.out, args.posterior, args.closure, progress)}")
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
        from silo.validation_runs import CodeChangedError
        from silo_io.run_log import RunLogError

        one_line = (SchedulerError, RunLogError, OutputError, CodeChangedError)
        if isinstance(exc, one_line) and not args.debug:
            print(f"silo: error: {exc}", file=sys.stderr)
            return 2
        raise
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
