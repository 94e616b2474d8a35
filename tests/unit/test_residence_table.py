"""The residence-time table schema: write-then-read round trip and one-line errors."""

import numpy as np
import pytest

from silo_io.experiment import Experiment
from silo_io.residence_table import (
    ResidenceTable,
    TableError,
    geometry_dict,
    parse_table,
    read_table,
    write_table,
)

ROWS = [
    {
        "test": "A",
        "level": 1,
        "z_m": 0.1,
        "offset_m": -0.06,
        "tracer": 1,
        "residence_s": 3.25,
        "ring": 1,
    },
    {
        "test": "A",
        "level": 1,
        "z_m": 0.1,
        "offset_m": 0.0,
        "tracer": 2,
        "residence_s": None,
        "ring": 0,
    },
    {
        "test": "B",
        "level": 2,
        "z_m": 0.2,
        "offset_m": 0.06,
        "tracer": 1,
        "residence_s": 0.5,
        "ring": None,
    },
]


def test_round_trip(tmp_path):
    t = ResidenceTable.from_rows(
        ROWS,
        geometry=geometry_dict("planar", width_m=0.65),
        meta={"source": "unit test"},
        experiment=Experiment(fill_height_m=0.87, discharge_rate_m3_s=4.97e-4),
    )
    write_table(t, tmp_path / "t.csv")
    back = read_table(tmp_path / "t.csv")
    assert back.geometry == {"kind": "planar", "width_m": 0.65}
    assert back.experiment.to_dict() == {"fill_height_m": 0.87, "discharge_rate_m3_s": 4.97e-4}
    assert back.experiment == t.experiment and back.experiment.discharge_time_s is None
    assert back.select(back.level == 1).experiment == back.experiment
    assert back.meta["source"] == "unit test"
    np.testing.assert_array_equal(back.test, t.test)
    np.testing.assert_array_equal(back.level, [1, 1, 2])
    np.testing.assert_allclose(back.offset_m, [-0.06, 0.0, 0.06])
    # a tracer that never left is an empty cell, read back as NaN
    assert np.isnan(back.residence_s[1]) and back.residence_s[2] == 0.5
    np.testing.assert_array_equal(back.ring, [1, 0, -1])
    assert (
        ",," in (tmp_path / "t.csv").read_text().splitlines()[4]
        or (tmp_path / "t.csv").read_text().splitlines()[4].count(",") == 6
    )
    assert back.tests == ["A", "B"] and len(back.for_test("A")) == 2


HEADER = "test,level,z_m,offset_m,tracer,residence_s\n"


@pytest.mark.parametrize(
    "body,expect",
    [
        ("A,1,0.1,0.0,1,abc\n", "row 2, column residence_s: expected float, got 'abc'"),
        ("A,x,0.1,0.0,1,3\n", "row 2, column level: expected int, got 'x'"),
        ("A,1,0.1,0.0,0,3\n", "row 2, column tracer: expected an integer >= 1"),
        ("A,1,0.1,0.0,1,-3\n", "row 2, column residence_s: expected a time > 0"),
        ("A,1,0.1,0.0,1,0\n", "row 2, column residence_s: expected a time > 0 (a marker leaves"),
        (
            "A,1,0.1,0.0,1,3\nA,1,0.1,0.06,1,4\n",
            "row 3, column tracer: tracer 1 of test A level 1 already given in row 2",
        ),
        ("A,1,0.1,0.0,1\n", "row 2: expected 6 cells, got 5"),
        ("A,1,,0.0,1,3\n", "row 2, column z_m: empty; expected float"),
        ("A,1,0.1,nan,1,3\n", "row 2, column offset_m: expected a finite number"),
    ],
)
def test_bad_cells(body, expect):
    with pytest.raises(TableError) as exc:
        parse_table(HEADER + body, where="t.csv")
    assert str(exc.value).startswith(f"t.csv: {expect}")


def test_wrong_unit_and_missing_column():
    with pytest.raises(TableError, match="t.csv: column z_mm: wrong unit; expected z_m"):
        parse_table("test,level,z_mm,offset_m,tracer,residence_s\n", where="t.csv")
    with pytest.raises(TableError, match="t.csv: header: missing column\\(s\\) residence_s"):
        parse_table("test,level,z_m,offset_m,tracer\n", where="t.csv")


def test_bad_experiment_header():
    bad = '# experiment: {"fill_height_mm": 870}\n' + HEADER + "A,1,0.1,0.0,1,3\n"
    with pytest.raises(
        TableError, match=r"<table>: header experiment key 'fill_height_mm': expected one of"
    ):
        parse_table(bad)
    with pytest.raises(TableError, match=r"header 'experiment': expected JSON"):
        parse_table("# experiment: {fill\n" + HEADER)


def test_discharge_record_round_trip_and_errors(tmp_path):
    """The experiment header's discharge record: written, read back, thinned when long, and
    a bad sample is a one-line error naming it."""
    t = np.linspace(0.0, 10.0, 1001)
    rec = {"t_s": t, "volume_m3": 0.01 * t}
    tab = ResidenceTable.from_rows(
        ROWS, experiment=Experiment(discharge_time_s=10.0, discharge_record=rec)
    )
    write_table(tab, tmp_path / "t.csv")
    back = read_table(tmp_path / "t.csv").experiment.discharge_record
    assert len(back.t_s) == 201 and back.t_s[0] == 0.0 and back.t_s[-1] == 10.0
    np.testing.assert_allclose(back.volume_m3, 0.01 * np.array(back.t_s), rtol=1e-12)
    with pytest.raises(
        ValueError,
        match="discharge_record sample 2: expected t_s increasing and volume_m3 non-decreasing",
    ):
        Experiment(discharge_record={"t_s": [0, 1, 2], "volume_m3": [0, 0.2, 0.1]})
    with pytest.raises(ValueError, match="discharge_record: expected an object with the keys"):
        Experiment(discharge_record=[0, 1])
    with pytest.raises(ValueError, match="sample 1: expected finite t_s and volume_m3 >= 0"):
        Experiment(discharge_record={"t_s": [0, float("nan")], "volume_m3": [0, 1]})


@pytest.mark.parametrize(
    "text, msg",
    [
        (
            "test,level,z_m,offset_m,tracer,residence_s,z_m\nA,1,0.1,0.0,1,3,0.1\n",
            "header: column(s) z_m given twice",
        ),
        (
            "# geometry: [1, 2]\n" + HEADER + "A,1,0.1,0.0,1,3\n",
            "header 'geometry': expected a JSON object, got list",
        ),
        (
            "# rows: 3\n" + HEADER + "A,1,0.1,0.0,1,3\nA,1,0.1,0.06,2,4\n",
            "header 'rows' says 3 rows, the file has 2 (cut short or edited?)",
        ),
        (
            '# geometry: {"kind": "planar", "width_m": 0.4, "outlet_centre_m": 0.2}\n'
            + HEADER
            + "A,1,0.1,0.25,1,3\n",
            "row 3, column offset_m: expected an offset inside the silo [-0.2, 0.2] m",
        ),
        (
            '# geometry: {"kind": "axisymmetric", "radius_m": 0.3}\n'
            + HEADER
            + "A,1,0.1,-0.31,1,3\n",
            "row 3, column offset_m: expected |offset| <= 0.3 m",
        ),
        (
            '# experiment: {"discharge_time_s": 20.0}\n' + HEADER + "A,1,0.1,0.0,1,45\n",
            "row 3, column residence_s: 45.0 s is beyond 2 x the discharge time (20 s)",
        ),
    ],
)
def test_impossible_tables_are_one_line_errors(text, msg):
    with pytest.raises(TableError) as exc:
        parse_table(text, where="t.csv")
    assert (
        str(exc.value).startswith("t.csv: ")
        and msg in str(exc.value)
        and "\n" not in str(exc.value)
    )


def test_a_written_table_cut_at_a_line_boundary_is_refused(tmp_path):
    t = ResidenceTable.from_rows(ROWS, geometry=geometry_dict("planar", width_m=0.65))
    write_table(t, tmp_path / "t.csv")
    lines = (tmp_path / "t.csv").read_text().splitlines(keepends=True)
    (tmp_path / "cut.csv").write_text("".join(lines[:-1]))
    with pytest.raises(TableError, match="header 'rows' says 3 rows, the file has 2"):
        read_table(tmp_path / "cut.csv")


def test_the_experiment_header_is_typed_and_checked():
    """The header is an Experiment (fields None when not recorded); a number that is not
    finite and >= 0 names its key; the JSON form holds the recorded keys only."""
    e = Experiment(fill_height_m=1, discharge_time_s=10.0)
    assert e.fill_height_m == 1.0 and isinstance(e.fill_height_m, float)
    assert e.angle_of_repose_deg is None and bool(e) and not Experiment()
    assert e.to_dict() == {"fill_height_m": 1.0, "discharge_time_s": 10.0}
    assert Experiment.from_dict(e.to_dict()) == e
    for bad in (-1.0, float("nan"), True, "0.87"):
        with pytest.raises(ValueError, match=r"^experiment fill_height_m: expected a finite"):
            Experiment(fill_height_m=bad)
    with pytest.raises(ValueError, match=r"^experiment: expected a JSON object, got list"):
        Experiment.from_dict([1, 2])
