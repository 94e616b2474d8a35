"""The synthetic experiment's files (silo_io.experiment_files): write-then-read round trip and
one-line errors naming file, row and column."""

import numpy as np
import pytest

from silo_io.experiment import Experiment
from silo_io.experiment_files import SURFACE_FILE, read_experiment, write_experiment
from silo_io.residence_table import ResidenceTable, TableError, geometry_dict

ROWS = [
    {
        "test": "tiny-seed1",
        "level": 1,
        "z_m": 0.05,
        "offset_m": x,
        "tracer": i + 1,
        "residence_s": t,
    }
    for i, (x, t) in enumerate([(-0.1, None), (0.0, 1.25), (0.1, 7.5)])
]


def test_round_trip(tmp_path):
    exp = Experiment(
        discharge_time_s=8.0,
        discharge_record={"t_s": [0.0, 1.0, 2.0], "volume_m3": [0.0, 0.01, 0.025]},
    )
    table = ResidenceTable.from_rows(
        ROWS, geometry=geometry_dict("planar", width_m=0.4), experiment=exp
    )
    surface = [
        {"t_s": 0.0, "x_m": [0.1, 0.3], "z_m": [0.2, 0.2]},
        {"t_s": 0.5, "x_m": [0.1, 0.2, 0.3], "z_m": [0.19, float("nan"), 0.19]},
    ]
    back = read_experiment(write_experiment(tmp_path / "e", table, surface))
    assert back.table.experiment == exp
    np.testing.assert_array_equal(back.table.residence_s, [np.nan, 1.25, 7.5])
    np.testing.assert_allclose(back.discharge_t_s, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(back.discharge_volume_m3, [0.0, 0.01, 0.025])
    assert [p["t_s"] for p in back.surface] == [0.0, 0.5]
    np.testing.assert_allclose(back.surface[1]["z_m"], [0.19, np.nan, 0.19])


def test_bad_cell_names_file_row_and_column(tmp_path):
    table = ResidenceTable.from_rows(ROWS)
    d = write_experiment(tmp_path / "e", table, [{"t_s": 0.0, "x_m": [0.1], "z_m": [0.2]}])
    (d / SURFACE_FILE).write_text("t_s,x_m,z_m\n0.0,0.1,high\n")
    with pytest.raises(
        TableError,
        match=r"surface_profiles.csv row 2, column z_m: expected a "
        r"number, got 'high'",
    ):
        read_experiment(d)
