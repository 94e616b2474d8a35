"""Bad thesis data: one-line errors naming file, row and column (issue 3 item 8)."""

import pytest

from analysis.thesis.loaders import data_path, load_table_3_3
from silo_io.residence_table import TableError

GOOD = data_path("table_3_3_bdc.csv").read_text()


def _edit(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new, 1)


def _error(text: str, loader=load_table_3_3, name: str = "table_3_3_bdc.csv") -> str:
    """The one-line error ``loader(text)`` raises, which must start with the file's name."""
    with pytest.raises(TableError) as exc:
        loader(text)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(f"{name}: ")
    return msg


def test_non_numeric_cell():
    msg = _error(_edit("BDC1,2,238,230", "BDC1,2,238,2x0"))
    assert "row 20, column t02: expected a number or a blank, got '2x0'" in msg


def test_negative_time():
    assert "column t01: expected a time >= 0" in _error(_edit("BDC1,2,238,230", "BDC1,2,-238,230"))


def test_duplicated_row():
    line = next(ln for ln in GOOD.splitlines() if ln.startswith("BDC1,2,"))
    assert "test BDC1 level 2 given twice" in _error(GOOD + line + "\n")


def test_tracer_outside_template():
    msg = _error(GOOD.replace(",t26\n", ",t26,t27\n", 1))
    assert "header: expected columns test, level, t01..t26" in msg and "t27" in msg


def test_unseeded_bdc3_tracer():
    msg = _error(_edit("BDC3,2,235,,220", "BDC3,2,235,5,220"))
    assert "column t02: BDC3 seeded only the 1st, 3rd and 5th tracer" in msg


# ---- Table 4.2 (Test PCB): the same four kinds of bad data, and a unit mismatch

from analysis.thesis.tables import load_table_3_1, load_table_4_2  # noqa: E402

PCB = data_path("table_4_2_pcb.csv").read_text()


def _pcb_error(text: str) -> str:
    return _error(text, load_table_4_2, "table_4_2_pcb.csv")


def test_pcb_unit_mismatch():
    # times given in seconds where the thesis prints hours
    msg = _pcb_error(PCB.replace("level3_hr", "level3_s", 1))
    assert "column level3_s: expected unit hr" in msg


def test_pcb_non_numeric_cell():
    msg = _pcb_error(PCB.replace("0.092,1,0.16,,0.29", "0.092,1,0.16,,O.29", 1))
    assert "column level3_hr: expected a number or a blank, got 'O.29'" in msg


def test_pcb_ring_outside_template():
    msg = _pcb_error(PCB.replace("\n0.466,1,", "\n0.5,1,", 1))
    assert "column radius_m: expected one of the template's rings" in msg and "'0.5'" in msg


def test_pcb_duplicated_marker():
    line = next(ln for ln in PCB.splitlines() if ln.startswith("0.921,3,"))
    assert "ring 0.921 m row 3 given twice" in _pcb_error(PCB + line + "\n")


def test_pcb_more_markers_than_seeded():
    # ring 0.092 m had 4 holes (Sec. 4.2.3): a 5th time at level 3 is impossible
    msg = _pcb_error(
        PCB.replace("0.092,4,,,0.30,,,,1.19", "0.092,4,,,0.30,,,,1.19\n0.092,5,,,0.31,,,,", 1)
    )
    assert "column level3_hr: more than 4 markers on ring 0.092 m" in msg


def test_pellet_table_duplicate_and_unit():
    good = data_path("table_3_1_pellet_sizes.csv").read_text()
    with pytest.raises(TableError, match=r"column pellet: pellet 7 given twice"):
        load_table_3_1(good.replace("\n8,4.8,4.0", "\n7,4.8,4.0", 1))
    with pytest.raises(TableError, match=r"column diameter_m: expected unit mm"):
        load_table_3_1(good.replace("diameter_mm", "diameter_m", 1))
