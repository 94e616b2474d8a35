"""Table 3.3 as transcribed, checked cell by cell against the thesis's own Table 3.4.

Source of every expected value: Zhang (1997) Table 3.4 (transcribed in
analysis/thesis/data/table_3_4_cov.csv), recomputed from our Table 3.3 with the sample
standard deviation (n - 1), which matches 94 of the 114 cells within 2 %; the population
standard deviation matches only 39. The 20 cells that differ are listed, with what was tried,
in docs/thesis_data.md; this test fails if any other cell moves away or a listed one comes right.
"""

import numpy as np
import pytest

from analysis.thesis.loaders import circle_of, load_table_3_3, load_table_3_4, ring_statistics

#: (level, statistic, circle) of the Table 3.4 cells our Table 3.3 does not reproduce within 2 %
DOCUMENTED = {
    (2, "average", 1),
    (2, "cov", 1),
    (2, "stdev", 1),  # Circle 1 at level 2: unexplained
    (2, "average", 5),
    (2, "cov", 5),  # thesis average 215.10 vs data 231.77
    (3, "cov", 2),
    (3, "stdev", 2),  # 2.6-2.8 %
    (4, "average", 1),
    (4, "cov", 1),
    (4, "stdev", 1),
    (5, "cov", 1),
    (5, "stdev", 1),
    (5, "average", 2),
    (5, "cov", 2),
    (5, "stdev", 2),  # as if BDC2 tracer 16 (59 s) were left out
    (5, "cov", 4),
    (5, "stdev", 4),
    (8, "cov", 2),
    (8, "stdev", 2),
    (8, "stdev", 5),
}


def test_table_3_3_shape_and_units():
    t = load_table_3_3()
    assert t.geometry == {
        "kind": "half-cylinder",
        "radius_m": 0.325,
        "outlet_diameter_m": 0.065,
        "outlet_offset_m": 0.0,
    }
    # BDC1 and BDC2: 8 levels x 26 tracers; BDC3: 7 levels (no level-3 row) x 16 seeded tracers
    assert len(t.for_test("BDC1")) == 208 and len(t.for_test("BDC2")) == 208
    assert len(t.for_test("BDC3")) == 7 * 16
    assert np.allclose(np.unique(t.z_m), 0.1 * np.arange(1, 9))  # 100 mm levels, in metres
    # level 1 of BDC1: circles 4-5 never left (dead zone); centre tracer left after 1.2 s
    l1 = t.for_test("BDC1").select(t.for_test("BDC1").level == 1)
    assert np.isnan(l1.residence_s[l1.ring >= 4]).all()
    assert l1.residence_s[l1.tracer == 26][0] == 1.2
    # the shifted BDC3 level-1 row lands on seeded tracers only (13, 15, 16, 18, 20, 21, 23, 25, 26)
    b3 = t.for_test("BDC3")
    got = sorted(b3.tracer[(b3.level == 1) & np.isfinite(b3.residence_s)].tolist())
    assert got == [13, 15, 16, 18, 20, 21, 23, 25, 26]
    assert circle_of(1) == 5 and circle_of(25) == 1 and circle_of(26) == 0


def test_table_3_4_recomputed_within_2_percent():
    ref = load_table_3_4()
    ours = ring_statistics(load_table_3_3(), ddof=1)
    assert len(ref) == 114
    off = {k for k, v in ref.items() if abs(ours[k] - v) > 0.02 * abs(v)}
    assert off == DOCUMENTED
    # 3.5.1 states "the average coefficient of variation was found to be 13.2 %". The mean of
    # Table 3.4's 38 CoV cells is 14.27 %, not 13.2 %: an inconsistency of the thesis. Leaving out
    # level 1 (whose circles straddle the FCB) gives 13.10 %, the nearest reading found.
    covs = {k: v for k, v in ref.items() if k[1] == "cov"}
    assert np.mean(list(covs.values())) == pytest.approx(14.27, abs=0.01)
    assert np.mean([v for k, v in covs.items() if k[0] != 1]) == pytest.approx(13.2, abs=0.15)


def test_eccentric_tables_and_their_corrections():
    from analysis.thesis.loaders import distance_from_outlet, load_table_3_5, load_table_3_7

    bde, bdh = load_table_3_5(), load_table_3_7()
    assert len(bde) == len(bdh) == 2 * 8 * 26
    # fully eccentric outlet against the wall (R - D/2 = 292.5 mm from the axis): Circle 5's
    # 5th tracer sits 7.5 mm from the outlet axis, its 1st one across the silo, 592.5 mm
    assert distance_from_outlet(5, 0.2925) == pytest.approx(0.0075)
    assert distance_from_outlet(1, 0.2925) == pytest.approx(0.5925)
    # BDH corrections (data file): BDH1 level 1's last value is the centre, t25 blank;
    # BDH2 level 4 shifted left so t01 = 207 s
    h1 = bdh.select((bdh.test == "BDH1") & (bdh.level == 1))
    assert h1.residence_s[h1.tracer == 26][0] == 206 and np.isnan(
        h1.residence_s[h1.tracer == 25][0]
    )
    h2 = bdh.select((bdh.test == "BDH2") & (bdh.level == 4))
    assert h2.residence_s[h2.tracer == 1][0] == 207 and h2.residence_s[h2.tracer == 26][0] == 112
    # physical sense of the offsets: at level 4, BDE's residence time rises with the distance
    # from the outlet along Circle 5 (tracers 5, 4, 3, 2, 1)
    e = bde.select((bde.test == "BDE1") & (bde.level == 4) & (bde.ring == 5))
    order = np.argsort(e.offset_m)
    assert np.all(np.diff(e.residence_s[order]) > 0)
