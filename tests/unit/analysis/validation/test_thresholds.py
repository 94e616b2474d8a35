"""Implied thresholds and errors against the threshold sweep (analysis.validation.thresholds) on
a manufactured truth family with known contours: the Gaussian channel of the kinematic model,
``s(f) = sigma sqrt(2 ln(1/f))`` for a share ``f`` of the axis speed."""

import json
import math

import numpy as np
import pytest

from analysis.validation.records import FcbError, FcbScores, RunScore
from analysis.validation.thresholds import (
    MethodPoints,
    implied_summary,
    method_points,
    run_thresholds,
    scenario_thresholds,
)
from silo_io.fcb_definitions import SWEEP
from silo_io.mcap_contract import jsonable

Z = np.array([0.1, 0.2, 0.3])
SIGMA = np.array([0.02, 0.03, 0.04])  # the channel's width per level [m]
V_AXIS_D_PER_S = 50.0  # the axis speed, in diameters per second, at every level
V_MEAN_D_PER_S = 10.0  # the mean downward speed [d/s]


def _sweep_truth():
    """Each definition's contour at the levels: relative ``f`` at ``sigma sqrt(2 ln 1/f)``;
    absolute ``v`` [d/s] at the share ``v / V_AXIS``; ``moved@W`` as ``1/W`` d/s."""
    out = {}
    for d in SWEEP:
        if d.kind == "relative_speed":
            f = d.value
        elif d.kind == "mean_speed":
            f = d.value * V_MEAN_D_PER_S / V_AXIS_D_PER_S
        else:
            f = d.speed_d_per_s() / V_AXIS_D_PER_S
        s = SIGMA * math.sqrt(2 * math.log(1 / f))
        out[d.name] = {"left": -s, "right": s}
    return out


def _error(estimate_m, z, side) -> FcbError:
    e = np.asarray(estimate_m, float)
    return FcbError(e, e, np.asarray(z, float), list(side), 0, 0, 0, 1, None, 0, 0, math.nan, 0)


def _points(f_right, f_left):
    est = np.concatenate(
        [SIGMA * math.sqrt(2 * math.log(1 / f_right)), SIGMA * math.sqrt(2 * math.log(1 / f_left))]
    )
    return _error(est, np.concatenate([Z, Z]), ["right"] * 3 + ["left"] * 3)


def test_an_estimate_on_a_contour_implies_its_threshold():
    """The estimate on the 3 % contour (between the sweep's 2 % and 5 %) implies 3 %: the
    interpolation in log threshold is exact for this family's log-like contours to 2 %."""
    pts = _points(0.03, 0.03)
    run = RunScore(fcb=FcbScores({"m": {"displacement": pts}}, {}, Z, 0.01, 0.5, _sweep_truth()))
    r = run_thresholds(method_points(run)["m"], _sweep_truth(), Z)
    np.testing.assert_allclose(r.implied["relative_speed"], 0.03, rtol=0.02)
    # 3 % of a 50 d/s axis speed is 1.5 d/s
    np.testing.assert_allclose(r.implied["absolute_speed"], 1.5, rtol=0.02)
    # and 0.15 of a 10 d/s mean speed
    np.testing.assert_allclose(r.implied["mean_speed"], 0.15, rtol=0.02)
    # the error against the 5 % truth is the gap between the two contours
    want = SIGMA * (math.sqrt(2 * math.log(1 / 0.03)) - math.sqrt(2 * math.log(1 / 0.05)))
    np.testing.assert_allclose(r.error_m["relative_speed@0.05"][:3], want, rtol=1e-12)


def test_estimates_outside_the_sweep_are_censored_not_dropped():
    pts = _points(0.001, 0.5)  # wider than the 0.5 % contour; narrower than the 20 % one
    r = run_thresholds(_mp(pts), _sweep_truth(), Z)
    assert (r.implied["relative_speed"][:3] == 0).all()
    assert np.isinf(r.implied["relative_speed"][3:]).all()
    s = implied_summary("relative_speed", r.implied["relative_speed"])
    assert (s.n, s.below, s.above) == (6, 3, 3)
    assert s.lo == 0 and math.isinf(s.hi)


def test_implied_summary_quantiles_and_no_answer():
    s = implied_summary("relative_speed", [0.01, 0.02, 0.03, np.nan, 0.04, 0.05])
    assert s.n == 5 and s.median == pytest.approx(0.03)
    assert s.lo == 0.01 and s.hi == 0.05
    empty = implied_summary("relative_speed", [np.nan])
    assert empty.n == 0 and math.isnan(empty.median)


def _mp(err):
    return MethodPoints(err.estimate_m, err.z_m, err.side)


def test_scenario_thresholds_pool_repeats_and_skip_logs_without_the_sweep():
    runs = [
        RunScore(
            fcb=FcbScores(
                {"m": {"displacement": _points(0.02, 0.02)}}, {}, Z, 0.01, 0.5, _sweep_truth()
            )
        ),
        RunScore(
            fcb=FcbScores(
                {"m": {"displacement": _points(0.05, 0.05)}}, {}, Z, 0.01, 0.5, _sweep_truth()
            )
        ),
        RunScore(fcb=FcbScores({"m": {"displacement": _points(0.5, 0.5)}}, {}, Z, 0.01, 0.5, {})),
    ]
    th = scenario_thresholds(runs)["m"]
    it = th.implied["relative_speed"]
    assert it.n == 12 and it.lo == pytest.approx(0.02) and it.hi == pytest.approx(0.05)
    # against the 2 % truth: run 1 is exact, run 2 too narrow by the contours' gap
    gap = SIGMA * (math.sqrt(2 * math.log(50)) - math.sqrt(2 * math.log(20))) / 0.01
    e = th.errors["relative_speed@0.02"]
    assert e.n == 12 and e.bias_d == pytest.approx(-np.mean(gap) / 2)
    # the scorecard JSON holds it (NaN and inf as null)
    json.dumps(jsonable(th), allow_nan=False)
