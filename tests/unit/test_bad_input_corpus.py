"""The bad-input corpus (tests/bad_inputs/, issue 12 item 8): every case ends in a clear
one-line error naming the file, key, cell or argument; no traceback, no silent acceptance, no
hang (each case is cut off after bad_inputs.HANG_S seconds)."""

import pytest

from tests.bad_inputs import all_cases, classify

CASES = all_cases()


def test_the_corpus_is_at_least_150_cases_over_every_kind_of_input():
    kinds = {c.id.split(":")[0] for c in CASES}
    assert len(CASES) >= 150
    assert kinds == {"scenario", "calibration", "cli", "log", "table", "experiment", "analysis"}
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_gets_one_clear_line(case, tmp_path):
    outcome, message = classify(case, tmp_path)
    assert outcome == "clear", message
