"""Bad thesis data: one-line errors naming file, row and column (issue 3 item 8)."""

import pytest

from analysis.thesis_data import _data_path, load_table_3_3
from silo_io.residence_table import TableError

GOOD = _data_path("table_3_3_bdc.csv").read_text()


def _edit(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new, 1)


def _error(text: str) -> str:
    with pytest.raises(TableError) as exc:
        load_table_3_3(text)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("table_3_3_bdc.csv: ")
    return msg


def test_non_numeric_cell():
    msg = _error(_edit("BDC1,2,238,230", "BDC1,2,238,2x0"))
    assert "row 20, column t02: expected a number or a blank, got '2x0'" in msg


def test_negative_time():
    assert "column t01: expected a time >= 0" in _error(_edit("BDC1,2,238,230", "BDC1,2,-238,230"))


def test_duplicated_row():
    line = next(l for l in GOOD.splitlines() if l.startswith("BDC1,2,"))
    assert "test BDC1 level 2 given twice" in _error(GOOD + line + "\n")


def test_tracer_outside_template():
    msg = _error(GOOD.replace(",t26\n", ",t26,t27\n", 1))
    assert "header: expected columns test, level, t01..t26" in msg and "t27" in msg


def test_unseeded_bdc3_tracer():
    msg = _error(_edit("BDC3,2,235,,220", "BDC3,2,235,5,220"))
    assert "column t02: BDC3 seeded only the 1st, 3rd and 5th tracer" in msg
