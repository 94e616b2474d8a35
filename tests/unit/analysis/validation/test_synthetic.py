"""The measurement model of synthetic experiments (issue 6, item 2): each part does what it
says, and only that (sources: the model's definition; sample statistics with stated bounds)."""

import numpy as np
import pytest

from analysis.validation.synthetic import MeasurementModel
from silo_io.experiment import Experiment
from silo_io.residence_table import ResidenceTable, geometry_dict


def _table(n=4000):
    rng = np.random.default_rng(0)
    t = rng.uniform(1.0, 10.0, n)
    t[::10] = np.nan  # 10 % never left
    rows = [
        {
            "test": "A",
            "level": 1 + i // 100,
            "z_m": 0.1,
            "offset_m": 0.0,
            "tracer": i % 100 + 1,
            "residence_s": None if not np.isfinite(x) else float(x),
        }
        for i, x in enumerate(t)
    ]
    return ResidenceTable.from_rows(
        rows,
        geometry=geometry_dict("planar", width_m=1.0),
        experiment=Experiment(discharge_time_s=12.0),
    )


def test_perfect_model_changes_nothing():
    t = _table()
    out = MeasurementModel().apply(t, np.random.default_rng(1), 12.0)
    np.testing.assert_array_equal(out.residence_s, t.residence_s)
    assert MeasurementModel().is_perfect and out.experiment == t.experiment


def test_timing_error():
    """sd 0.2 s: the sample sd of the differences within 5 % (4000 values: 2.2 % standard error)."""
    t = _table()
    out = MeasurementModel(timing_sd_s=0.2).apply(t, np.random.default_rng(1))
    d = out.residence_s - t.residence_s
    ok = np.isfinite(d)
    assert np.std(d[ok]) == pytest.approx(0.2, rel=0.05) and abs(np.mean(d[ok])) < 0.02
    assert np.array_equal(np.isfinite(out.residence_s), np.isfinite(t.residence_s))


def test_timing_error_never_records_an_exit_after_the_discharge():
    """A timing error as large as the margin to the end (tiny's discharge is 3 s, the thesis's
    stop watch 0.5 s) records the late exits at the end, never after it: the FCB methods refuse
    a time beyond the discharge (a tiny validation at 0.5 s crashed on it)."""
    from analysis.core.tracer_groups import check_usable

    t = _table()
    end = float(np.nanmax(t.residence_s)) + 0.1
    out = MeasurementModel(timing_sd_s=0.5).apply(t, np.random.default_rng(3), end)
    assert np.nanmax(out.residence_s) == end  # some were clipped, none is later
    assert (
        np.nanmax(MeasurementModel(timing_sd_s=0.5).apply(t, np.random.default_rng(3)).residence_s)
        > end
    )
    check_usable(out, "the FCB methods", end)  # the check that refused the unclipped times


def test_lost_markers_and_dead_zone():
    """30 % lost: the blank share rises from 10 % to 10 + 0.3 x 90 = 37 % (+- 3 % at 4000);
    'end_time' records the never-left markers at the end of discharge."""
    t = _table()
    lost = MeasurementModel(lost_fraction=0.3).apply(t, np.random.default_rng(2))
    assert np.mean(np.isnan(lost.residence_s)) == pytest.approx(0.37, abs=0.03)
    dug = MeasurementModel(dead_zone="end_time").apply(t, np.random.default_rng(2), 12.0)
    assert np.all(dug.residence_s[np.isnan(t.residence_s)] == 12.0)


def test_bad_model():
    with pytest.raises(ValueError, match="lost_fraction < 1"):
        MeasurementModel(lost_fraction=1.0)
    with pytest.raises(ValueError, match="dead_zone: expected blank or end_time"):
        MeasurementModel(dead_zone="dug")
