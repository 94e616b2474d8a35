"""The bad-input corpus (issue 12 item 8): every case a user could hand the project, with the
one-line message it must get.

Each :class:`Case` builds its input in a temporary folder and either runs the ``silo``
command in-process (``argv``) or calls an API reader (``call``). :func:`classify` runs one
case and says what happened:

``clear``      a non-zero exit (or the expected exception) with one line matching ``expect``
``traceback``  an unexpected exception, or a traceback on stderr
``silent``     exit status 0 / no exception: the bad input was accepted
``unclear``    the right kind of failure with a message that is not one line or does not match
``hang``       still running after :data:`HANG_S` seconds

``tests/unit/test_bad_input_corpus.py`` asserts ``clear`` for every case;
``python -m tests.bad_inputs`` prints the tally (the issue's figures).
"""

from __future__ import annotations

from tests.bad_inputs.calibrations import calibration_cases
from tests.bad_inputs.case import HANG_S, Case
from tests.bad_inputs.commands import cli_cases
from tests.bad_inputs.degenerate import analysis_cases
from tests.bad_inputs.files import experiment_cases, log_cases, table_cases
from tests.bad_inputs.scenarios import scenario_cases

__all__ = ["HANG_S", "Case", "all_cases", "classify", "tally"]


def all_cases() -> list[Case]:
    return (
        scenario_cases()
        + calibration_cases()
        + cli_cases()
        + log_cases()
        + table_cases()
        + experiment_cases()
        + analysis_cases()
    )


from tests.bad_inputs.run import classify, tally  # noqa: E402 (it needs all_cases)
