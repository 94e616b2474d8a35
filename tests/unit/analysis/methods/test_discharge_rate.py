"""Discharge-rate correlations (3.1)-(3.7) against the thesis's 3.8, and the 2-D Beverloo fit."""

import math

import numpy as np
import pytest

from analysis.methods import discharge_rate as dr

# 3.8: polypropylene pellets, 65 mm semicircular outlet, rho_b = 0.52 rho_s, rho_s = 1060 kg/m^3
# (specific gravity 1.06, 3.3.1), beta = 34 deg (3.3.3), measured 4.97e-4 m^3/s (3.8, 6.2.1.2)
D, X, RHO_S, BETA, MEASURED = 0.065, 0.0033, 1060.0, 34.0, 4.97e-4
RHO_B = 0.52 * RHO_S


def _error(W):
    return (dr.semicircle_volume_rate(W, RHO_B) - MEASURED) / MEASURED


def test_beverloo_overpredicts_by_about_30_percent():
    """3.8: "the Beverloo equation ... overpredicted the discharge rate by some 30.0 %"."""
    assert _error(dr.beverloo(D, X, RHO_B)) == pytest.approx(0.30, abs=0.015)


def test_range_of_differences():
    """3.8: "The difference is in the range of 2.7 % to 31.0 %" - reproduced as 2.6-31.3 % by
    the five correlations printed consistently; (3.7) as printed is dimensionally wrong
    (D/4 where pi/4 belongs, docs/thesis_data.md) and is checked in its corrected form."""
    errs = [
        abs(_error(W))
        for W in (
            dr.deming_mehring(D, X, RHO_B, BETA),
            dr.fowler_glastonbury(D, X, RHO_B),
            dr.beverloo(D, X, RHO_B),
            dr.brown_richards(D, X, RHO_S),
            dr.harmens(D, X, RHO_S, BETA),
        )
    ]
    assert min(errs) == pytest.approx(0.027, abs=0.005)
    assert max(errs) == pytest.approx(0.310, abs=0.005)
    printed = abs(_error(dr.al_din_gunn(D, X, RHO_B)))
    corrected = abs(_error(dr.al_din_gunn(D, X, RHO_B) * math.pi / D))
    assert printed > 0.9 and 0.027 <= corrected <= 0.31


def test_fit_beverloo_2d_recovers_manufactured_constants():
    rng = np.random.default_rng(0)
    x = 0.009
    widths = np.array([0.045, 0.055, 0.065, 0.08, 0.1])
    q = dr.beverloo_2d(widths, x, 0.62, 1.6) * (1 + 0.01 * rng.standard_normal(len(widths)))
    p, res = dr.fit_beverloo_2d(widths, q, x)
    assert res.success
    assert p["C"] == pytest.approx(0.62, abs=3 * p["C_stderr"] + 0.01)
    assert p["k"] == pytest.approx(1.6, abs=3 * p["k_stderr"] + 0.05)
    with pytest.raises(RuntimeError, match="3 or more outlet widths"):
        dr.fit_beverloo_2d(widths[:2], q[:2], x)


@pytest.mark.parametrize("factor", [0.3, 3.0])
def test_fit_beverloo_2d_does_not_depend_on_its_start(factor):
    """Issue 14 item 1: from 0.3 and 3 x the answer the fit lands on the same C and k (1e-4)."""
    x = 0.009
    widths = np.array([0.045, 0.055, 0.065, 0.08, 0.1])
    q = dr.beverloo_2d(widths, x, 0.62, 1.6) * (
        1 + 0.01 * np.random.default_rng(0).standard_normal(5)
    )
    ref, _ = dr.fit_beverloo_2d(widths, q, x)
    p, _ = dr.fit_beverloo_2d(widths, q, x, x0=(factor * ref["C"], factor * ref["k"]))
    assert p["C"] == pytest.approx(ref["C"], rel=1e-4)
    assert p["k"] == pytest.approx(ref["k"], rel=1e-4)
