"""Batched finite-difference Jacobians (:mod:`analysis.core.batched`, issue 14 item 6).

The speed-up may not move a fit by a bit: the fan depends on the last bits of its input
(``docs/uncertainty.md``), so a Jacobian that differed in its last bits would move the
scorecard. Each test compares against scipy's own one-point-at-a-time evaluation, exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares

import analysis.inverse.single_path as single_path
import analysis.inverse.stream_tubes as stream_tubes
from analysis.core.batched import BatchedSteps
from analysis.core.geometry import HalfCylinderGeometry, PlanarGeometry
from analysis.inverse.residence_field import ResidenceField
from analysis.thesis.tables import load_table_8_1


def _one_at_a_time(fun, xs):
    """scipy's default map: the residual called once per stepped point."""
    return list(map(fun, xs))


def _rosenbrock(x):
    """Rosenbrock's residuals, ``(n,)`` or a batch ``(P, n)`` of points."""
    return np.stack([10 * (x[..., 1] - x[..., 0] ** 2), 1 - x[..., 0]], axis=-1)


def test_batched_steps_give_scipy_its_own_jacobian():
    """least_squares with the batched map ends where scipy's own map ends, bit for bit, with
    the same evaluation counts; and the residual is not called once per step."""
    calls = []

    def counted(x):
        calls.append(np.shape(x))
        return _rosenbrock(x)

    plain = least_squares(_rosenbrock, [-1.2, 1.0], bounds=([-2, -2], [2, 2]))
    batched = least_squares(
        counted, [-1.2, 1.0], bounds=([-2, -2], [2, 2]), workers=BatchedSteps(counted)
    )
    np.testing.assert_array_equal(batched.x, plain.x)
    assert (batched.nfev, batched.njev, batched.cost) == (plain.nfev, plain.njev, plain.cost)
    assert batched.x == pytest.approx([1.0, 1.0], abs=1e-8)  # the known minimum
    assert all(shape in ((2,), (2, 2)) for shape in calls)  # points, or both steps at once


def test_batched_steps_of_no_points_is_empty():
    assert BatchedSteps(_rosenbrock)(_rosenbrock, iter(())) == []


def _table_8_1_field(mode):
    t = load_table_8_1()
    return ResidenceField.from_grid(t["z_m"], t["r_m"], t["residence_s"], 246.0, mode=mode)


def _planar_field():
    """Table 8.1's times mirrored onto both sides of a planar outlet (a jump at each edge)."""
    f = _table_8_1_field("jump")
    s = np.concatenate([-f.s_m[:0:-1], f.s_m])
    T = np.concatenate([f.T_s[:, :0:-1], f.T_s], axis=1)
    return ResidenceField.from_grid(f.z_m, s, T, 246.0, mode="jump")


FANS = {
    "half-cylinder": (HalfCylinderGeometry(0.325, 0.0), lambda: _table_8_1_field("jump"), 4.97e-4),
    "planar": (PlanarGeometry(0.65, 0.325, 0.04), _planar_field, 1e-3),
}


@pytest.mark.parametrize("tube_mean", stream_tubes.TUBE_MEANS)
@pytest.mark.parametrize("case", FANS)
def test_the_fan_fits_as_with_one_residual_at_a_time(case, tube_mean, monkeypatch):
    """The fan's batched residual equals its single evaluations row for row, and the fan
    fitted with it is the fan fitted with scipy's own map, to the bit (Table 8.1's times,
    jump mode, so the objective has the jumps that make the fan sensitive to its last bits);
    the batched edge-interval Jacobian equals the one of single calls too."""
    g, field, rate = FANS[case]
    fast = stream_tubes.fit_stream_tubes(g, field(), rate, n_tubes=4, tube_mean=tube_mean)
    x = fast.result.x
    steps = x + np.random.default_rng(1).normal(0.0, 1e-3, (6, len(x)))
    np.testing.assert_array_equal(
        fast.residuals(steps), np.array([fast.residuals(p) for p in steps])
    )
    monkeypatch.setattr(stream_tubes, "BatchedSteps", lambda batch: _one_at_a_time)
    slow = stream_tubes.fit_stream_tubes(g, field(), rate, n_tubes=4, tube_mean=tube_mean)
    np.testing.assert_array_equal(fast.result.x, slow.result.x)
    assert (fast.result.nfev, fast.result.cost) == (slow.result.nfev, slow.result.cost)
    np.testing.assert_array_equal(
        stream_tubes.one_sided_jacobian(fast.residuals, x, batched=True),
        stream_tubes.one_sided_jacobian(fast.residuals, x),
    )


@pytest.mark.parametrize("to_outlet", [True, False])
def test_a_path_fits_as_with_one_residual_at_a_time(to_outlet, monkeypatch):
    """A path fit Eq. (7.13) on Table 8.1 (from r0 = 50 mm, where F has several minima, so the
    multi-start runs) with the batched Jacobian is the fit with scipy's own map, to the bit;
    with a varying rate Eq. (7.21) too."""
    from analysis.models.discharge import Discharge

    field = _table_8_1_field("bilinear")
    half = HalfCylinderGeometry(0.325, 0.065)
    zn = np.arange(7, 0, -1) / 10
    q = Discharge(lambda t: 4.97e-4 * (1 + t / 1000.0), 5000.0)
    for discharge in (None, q):
        kw = dict(discharge=discharge, to_outlet=to_outlet)
        fast = single_path.fit_path(half, field, 0.05, zn, **kw)
        with monkeypatch.context() as m:
            m.setattr(single_path, "BatchedSteps", lambda batch: _one_at_a_time)
            slow = single_path.fit_path(half, field, 0.05, zn, **kw)
        np.testing.assert_array_equal(fast.result.x, slow.result.x)
        assert (fast.F, fast.result.nfev) == (slow.F, slow.result.nfev)
