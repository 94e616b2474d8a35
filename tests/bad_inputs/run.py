"""Running a case: :func:`classify` says what happened (the package docstring), :func:`tally` runs them all."""

from __future__ import annotations

import contextlib
import io
import re
import signal
from pathlib import Path

from tests.bad_inputs.case import HANG_S, Case


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang


def classify(case: Case, tmp: Path) -> tuple[str, str]:
    """(outcome, message) of one case (module docstring)."""
    from silo.cli import main

    err = io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_S)
    try:
        made = case.make(tmp)
        if callable(made):
            try:
                made()
            except case.error as exc:
                return _judge(str(exc), case.expect, "")
            return "silent", "no exception"
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()) as out:
            try:
                status = main(made)
            except SystemExit as exc:  # argparse
                status = exc.code
        if status == 0:
            return "silent", "exit status 0"
        text = err.getvalue().strip() or out.getvalue().strip()
        if status != case.status:
            return "unclear", f"exit status {status}: {text}"
        return _judge(text, case.expect, text)
    except _Hang:
        return "hang", f"still running after {HANG_S} s"
    except Exception as exc:  # noqa: BLE001 - the point is to catch what escapes
        return "traceback", f"{type(exc).__name__}: {exc}"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _judge(message: str, expect: str, stderr: str) -> tuple[str, str]:
    if "Traceback" in stderr:
        return "traceback", stderr.splitlines()[-1]
    if "\n" in message.strip() or not re.search(expect, message):
        return "unclear", message
    return "clear", message


def tally() -> dict[str, int]:
    """Run the whole corpus; counts per outcome, printed with every case that is not clear."""
    import tempfile

    from tests.bad_inputs import all_cases  # the package's (it imports this module)

    counts: dict[str, int] = {}
    for case in all_cases():
        with tempfile.TemporaryDirectory() as tmp:
            outcome, msg = classify(case, Path(tmp))
        counts[outcome] = counts.get(outcome, 0) + 1
        if outcome != "clear":
            print(f"{outcome:9s} {case.id}: {msg}")
    return counts
