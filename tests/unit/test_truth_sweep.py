"""The truth FCB's threshold sweep on manufactured fields with known contours."""

import math

import numpy as np
import pytest

from dem import truth, truth_sweep
from silo_io import fcb_definitions as fd
from tests.unit.test_truth import _bed

WIDTH, AXIS, D = 0.4, 0.2, 0.01


def _gaussian_field(sigma=0.05, w0=0.2):
    """Downward speed ``w0 exp(-(x - a)^2 / (2 sigma^2))`` in every row of a hexagonal bed:
    the contour at a share ``f`` of the axis speed is ``a +- sigma sqrt(2 ln(1/f))`` and the
    one at an absolute speed ``v`` is ``a +- sigma sqrt(2 ln(w0/v))``."""
    x, z, r = _bed(WIDTH, 0.3, D)
    vz = -w0 * np.exp(-((x - AXIS) ** 2) / (2 * sigma**2))
    grid = truth.CellGrid(WIDTH, 0.32, 0.02)
    return grid, truth.coarse_grain(grid, x, z, np.zeros_like(x), vz, r), (x, z, r)


def test_sweep_contours_match_the_analytic_field():
    sigma, w0 = 0.05, 0.2
    grid, f, _ = _gaussian_field(sigma, w0)
    moved = {w: np.zeros_like(f.vx) for w in fd.WINDOWS_S}
    mean_w = 0.05  # [m/s]
    sweep = truth_sweep.fcb_sweep(grid, f, AXIS, D, moved, mean_w)
    rows = (grid.z_centres > 0.03) & (grid.z_centres < 0.25)
    for defn in fd.SWEEP:
        if defn.kind == "relative_speed":
            want = sigma * math.sqrt(2 * math.log(1 / defn.value))
        elif defn.kind in ("absolute_speed", "mean_speed"):
            thr = defn.value * (D if defn.kind == "absolute_speed" else mean_w)
            want = sigma * math.sqrt(2 * math.log(w0 / thr)) if w0 > thr else math.nan
        else:
            want = math.nan  # nothing moved: no boundary
        b = sweep[defn.name]
        if not math.isfinite(want):
            assert np.isnan(b.right_m[rows]).all(), defn.name
            continue
        want = min(want, WIDTH / 2)
        # half a cell of the rule plus the cell average's blur of the contour (half a cell)
        np.testing.assert_allclose(
            b.right_m[rows] - AXIS, want, atol=grid.cell_x, err_msg=defn.name
        )
        np.testing.assert_allclose(AXIS - b.left_m[rows], want, atol=grid.cell_x, err_msg=defn.name)


def test_sweep_headline_thresholds_agree_with_fcb_truth():
    """``relative_speed@0.01`` and ``absolute_speed@1`` are the headline definitions."""
    grid, f, _ = _gaussian_field()
    moved = {w: np.zeros_like(f.vx) for w in fd.WINDOWS_S}
    sweep = truth_sweep.fcb_sweep(grid, f, AXIS, D, moved, math.nan)
    head = truth.fcb_truth(grid, f, AXIS, D)
    assert np.isnan(sweep["mean_speed@0.7"].right_m).all()  # no rate yet: no boundary
    for name, defn in (
        ("relative_speed", "relative_speed@0.01"),
        ("absolute_speed", "absolute_speed@1"),
    ):
        np.testing.assert_array_equal(getattr(head, name).right_m, sweep[defn].right_m)
        np.testing.assert_array_equal(getattr(head, name).left_m, sweep[defn].left_m)


def test_moved_windows_count_one_diameter_in_the_window():
    """Particles at |x - a| < 0.1 m move down at 4 mm/s, the rest stand: after 5 s the 1-s
    window sees no motion (4 mm < d = 10 mm), the 5-s and 10-s windows see the channel."""
    x, z, r = _bed(WIDTH, 0.3, D)
    v = np.where(np.abs(x - AXIS) < 0.1, -0.004, 0.0)
    grid = truth.CellGrid(WIDTH, 0.32, 0.02)
    mw = truth_sweep.MovedWindows(x, z, (1.0, 5.0, 10.0))
    p = np.arange(len(x))
    for t in np.arange(0.0, 6.01, 0.1):
        share = mw.share(grid, t, p, x, z + v * t, D)
    # at t = 6 s: moved 24 mm since opening, 4 mm in the last second, 20 mm in the last 5 s
    rows = (grid.z_centres > 0.05) & (grid.z_centres < 0.25)
    assert np.nanmax(share[1.0][rows]) == 0.0
    for w in (5.0, 10.0):
        inside = np.abs(grid.x_centres - AXIS) < 0.09
        outside = np.abs(grid.x_centres - AXIS) > 0.11
        assert np.nanmin(share[w][rows][:, inside]) == 1.0, w
        assert np.nanmax(share[w][rows][:, outside]) == 0.0, w


def test_mean_downward_speed_is_the_bulk_rate_of_the_last_second_over_the_width():
    t = np.arange(0.0, 3.01, 0.1)
    area = np.where(t < 1.0, 0.0, 0.02 * (t - 1.0))  # 0.02 m^2/s of solid from t = 1 s
    w = truth_sweep.mean_downward_speed(t, area, 0.8, 0.5)
    assert w == pytest.approx(0.02 / 0.8 / 0.5)
    assert math.isnan(truth_sweep.mean_downward_speed(t[:1], area[:1], 0.8, 0.5))


def test_moved_windows_keep_only_what_the_longest_window_needs():
    x, z, r = _bed(0.1, 0.1, D)
    mw = truth_sweep.MovedWindows(x, z, (1.0, 2.0))
    grid = truth.CellGrid(0.1, 0.1, 0.02)
    for t in np.arange(0.0, 10.0, 0.1):
        mw.share(grid, t, np.arange(len(x)), x, z, D)
    assert len(mw._history) <= 22  # 2 s at 10 Hz, and one frame older


@pytest.mark.parametrize(
    "name, message",
    [
        ("relative_speed", "kind@threshold"),
        ("speed@0.1", "kind"),
        ("relative_speed@1.5", "below 1"),
        ("moved@-2", "expected > 0"),
        ("absolute_speed@nan", "kind@threshold"),
    ],
)
def test_bad_definition_names_are_refused_in_one_line(name, message):
    with pytest.raises(ValueError, match=message):
        fd.parse(name)


def test_definition_names_round_trip():
    for defn in fd.SWEEP:
        assert fd.parse(defn.name) == defn
    assert fd.parse("moved@2").speed_d_per_s() == 0.5
    assert fd.parse("relative_speed@0.05").label == "5 % of the axis speed"
