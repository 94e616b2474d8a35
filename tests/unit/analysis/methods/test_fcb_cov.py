"""CoV-peak FCB: the weighting formula on manufactured CoVs, and the thesis's level 1."""

import numpy as np
import pytest

from analysis.methods.fcb_cov import band_from_peak, cov_peak, ring_covs
from analysis.thesis.loaders import load_table_3_3, load_table_3_6
from silo_io.residence_table import ResidenceTable, geometry_dict


def test_weighting_formula():
    r = np.array([0.0, 0.06, 0.12, 0.18, 0.24])
    # symmetric neighbours: band centred on the peak
    assert band_from_peak(r, np.array([1, 10, 30, 10, 1.0]), 0.06) == pytest.approx(
        (0.12, 0.12, 0.03)
    )
    # r_c = (20 (0.12 - 0.03) + 10 (0.12 + 0.03)) / 30 = 0.11: leans to the inner neighbour
    assert band_from_peak(r, np.array([1, 20, 30, 10, 1.0]), 0.06)[0] == pytest.approx(0.11)
    # peak at the last distance: only the inner neighbour weighs, band's centre at r_p - s/2
    assert band_from_peak(r, np.array([1, 2, 3, 4, 9.0]), 0.06)[0] == pytest.approx(0.21)


def test_planar_sides_from_pooled_tests():
    """Three tests; at |x| = 0.10 m the times scatter (CoV 50 %), elsewhere 1 %."""
    rows = []
    for k, test in enumerate(("A", "B", "C")):
        for n, x in enumerate((-0.15, -0.10, -0.05, 0.0, 0.05, 0.10, 0.15), start=1):
            base = 10.0 if abs(x) < 0.08 else 100.0
            spread = 0.5 if abs(x) == 0.10 else 0.01
            rows.append(
                {
                    "test": test,
                    "level": 1,
                    "z_m": 0.1,
                    "offset_m": x,
                    "tracer": n,
                    "residence_s": base * (1 + spread * (k - 1)),
                }
            )
    t = ResidenceTable.from_rows(
        rows, geometry=geometry_dict("planar", width_m=0.4, outlet_centre_m=0.2)
    )
    r = cov_peak(t)
    assert r.peak_m["left"][0] == pytest.approx(0.10) and r.peak_m["right"][0] == pytest.approx(
        0.10
    )
    # equal neighbour CoVs (1 %): centred on the peak, band 0.05 m wide
    assert r.band_lo_m["right"][0] == pytest.approx(0.075) and r.band_hi_m["right"][
        0
    ] == pytest.approx(0.125)


def test_concentric_level_1_band_contains_table_3_6():
    """Pooled over BDC1-3, the level-1 CoV peaks at Circle 1 (r = 60 mm, 34.8 %, Table 3.4);
    the 60 mm band leans inwards, to the centre tracer's 14.3 % against Circle 2's 31.0 %,
    and contains Table 3.6's fully developed FCB radius at z = 100 mm (88.2 mm)."""
    r = cov_peak(load_table_3_3())
    assert r.peak_m["radial"][0] == pytest.approx(0.060)
    assert (
        r.band_lo_m["radial"][0] <= load_table_3_6()["concentric_m"][0] <= r.band_hi_m["radial"][0]
    )


def test_pooled_cov_result_is_aligned_to_a_run_missing_a_level():
    """A pooled CoV-peak FCB over 8 levels scored on a run whose table has 7 (a level above
    its settled surface): matched by height, NaN where the run has no level (it crashed)."""
    import numpy as np

    from analysis.methods.fcb_cov import CovPeakResult
    from analysis.validation.fcb_scores import _on_levels

    r = CovPeakResult(
        z_m=np.array([0.1, 0.2, 0.3]),
        fcb_m={"left": np.array([1.0, 2.0, 3.0])},
        band_lo_m={"left": np.array([0.5, 1.5, 2.5])},
        band_hi_m={"left": np.array([1.5, 2.5, 3.5])},
    )
    a = _on_levels(r, np.array([0.1, 0.3]))
    np.testing.assert_array_equal(a.fcb_m["left"], [1.0, 3.0])
    np.testing.assert_array_equal(a.band_hi_m["left"], [1.5, 3.5])
    b = _on_levels(r, np.array([0.1, 0.25]))
    assert b.fcb_m["left"][0] == 1.0 and np.isnan(b.fcb_m["left"][1])


def _ring_covs_one_at_a_time(dist, times):
    """The rings' CoVs one ring at a time with numpy's own mean and std (the reference)."""
    r = np.unique(dist)
    c = np.full(len(r), np.nan)
    for j, d in enumerate(r):
        v = times[dist == d]
        if len(v) >= 2 and v.mean() > 0:
            c[j] = 100 * v.std(ddof=1) / v.mean()
    return r, c


def test_ring_covs_all_at_once_equal_numpy_one_ring_at_a_time():
    rng = np.random.default_rng(7)
    # rings of 1-8 markers in shuffled order (a pooled planar template has 1-6): bit for bit
    dist = rng.permutation(np.repeat(np.arange(12) * 0.025, rng.integers(1, 9, 12)))
    times = rng.uniform(5.0, 80.0, len(dist))
    r, c = ring_covs(dist, times)
    r_ref, c_ref = _ring_covs_one_at_a_time(dist, times)
    np.testing.assert_array_equal(r, r_ref)
    np.testing.assert_array_equal(c, c_ref)  # NaN where a ring has one marker, as numpy's
    assert np.isnan(c[np.bincount(np.unique(dist, return_inverse=True)[1]) == 1]).all()
    # longer rings, which numpy sums pairwise: equal to 1e-13 relative
    dist = np.repeat([0.0, 0.05, 0.1], [40, 17, 9])
    times = rng.uniform(5.0, 80.0, len(dist))
    np.testing.assert_allclose(
        ring_covs(dist, times)[1], _ring_covs_one_at_a_time(dist, times)[1], rtol=1e-13
    )


def test_ring_covs_leave_out_a_ring_whose_mean_is_not_positive():
    r, c = ring_covs(np.array([0.0, 0.0, 0.1, 0.1]), np.array([0.0, 0.0, 2.0, 4.0]))
    assert np.isnan(c[0]) and c[1] == pytest.approx(100 * np.std([2.0, 4.0], ddof=1) / 3.0)
