"""The transcribed tables checked against the thesis's own summaries (SPEC section 3).

Sources of the expected values: Zhang (1997) Table 4.3 (recomputed from Table 4.2), Table 8.1
(from Table 3.3), Table 3.2 (from Table 3.1), Table 5.2 (from Table 5.1), and the text of
4.5.1, 4.5.2.3 and 6.2.1.1 for Test PCB. Every cell outside 2 % is listed here and explained
in docs/thesis_data.md.
"""

import math

import numpy as np
import pytest

from analysis.thesis.checks import (
    compare_cells,
    pcb_volume_checks,
    recompute_table_4_3,
    recompute_table_8_1,
    table_3_2_from_3_1,
    table_5_2_from_5_1,
    table_8_1_as_cells,
)
from analysis.thesis.loaders import load_table_3_3
from analysis.thesis.tables import (
    load_inverse_table,
    load_table_4_2,
    load_table_4_3,
    load_table_8_1,
    pcb_discharge_rate_m3_s,
    pcb_remaining_volume_m3,
)

#: Table 4.3 cells outside 2 % that rounding Table 4.2 to 0.01 hr explains (the bound of
#: cov_rounding_bound_pct, plus the 0.005 point of the printed CoV's own rounding)
ROUNDING_4_3 = {
    (2, "cov", 4),
    (2, "cov", 5),
    (3, "cov", 1),
    (3, "cov", 2),
    (3, "cov", 4),
    (4, "cov", 4),
    (4, "cov", 5),
    (5, "cov", 1),
    (5, "cov", 5),
    (6, "cov", 1),
    (6, "cov", 2),
    (6, "cov", 4),
    (6, "cov", 5),
    (7, "cov", 1),
    (7, "cov", 2),
}
#: ... and the one it does not: level 4, ring 2 (0.466 m), printed 20.45 %, ours 18.09 %
UNEXPLAINED_4_3 = {(4, "cov", 2)}
#: Table 8.1 cells (level, ring) outside 2 % of the mean of Table 3.3 (docs/thesis_data.md)
DOCUMENTED_8_1 = {(1, 2), (2, 1), (2, 2), (4, 3), (5, 2), (6, 1), (8, 2)}


def test_table_4_2_shape():
    t = load_table_4_2()
    # 7 levels x (4 + 4 x 8) markers = 252 seeded (Sec. 4.4); the table prints 161 times
    assert len(t) == 252
    assert np.isfinite(t.residence_s).sum() == 161
    assert t.residence_s[np.isfinite(t.residence_s)].max() == pytest.approx(3.50 * 3600)


def test_table_4_3_recomputed():
    printed = load_table_4_3()
    ours, bound = recompute_table_4_3(load_table_4_2())
    assert len(printed) == 55
    rows = compare_cells(printed, ours)
    off = {r.key for r in rows if not r.ok}
    assert off == ROUNDING_4_3 | UNEXPLAINED_4_3
    for r in rows:
        if r.key in ROUNDING_4_3:
            assert abs(r.ours - r.thesis) <= bound[r.key] + 0.005
        if r.key in UNEXPLAINED_4_3:
            assert abs(r.ours - r.thesis) > bound[r.key] + 0.005
    # every average is within 2 % (level 4 ring 1 is one marker: 0.49 hr against 0.485)
    assert all(r.ok for r in rows if r.key[1] == "average")


def test_table_8_1_recomputed_from_table_3_3():
    printed = table_8_1_as_cells(load_table_8_1())
    assert len(printed) == 46
    rows = compare_cells(printed, recompute_table_8_1(load_table_3_3()))
    assert {r.key for r in rows if not r.ok} == DOCUMENTED_8_1
    # level 6, r = 60 mm: 17.9 s is below every one of its 12 values (18-23 s), so it cannot be
    # their mean: an error in Table 8.1
    t = load_table_3_3()
    v = t.residence_s[(t.level == 6) & (t.ring == 1) & np.isfinite(t.residence_s)]
    assert v.min() > 17.9


def test_table_3_2_from_table_3_1():
    printed, ours = table_3_2_from_3_1()
    off = {r.key for r in compare_cells(printed, ours) if not r.ok}
    # the diameters agree; the thickness statistics do not (Table 3.1 has 4.0 and 2.1 mm)
    assert off == {"thickness_max", "thickness_min", "thickness_mean", "thickness_cov"}
    assert ours["thickness_max"] == pytest.approx(4.0e-3) and ours[
        "thickness_min"
    ] == pytest.approx(2.1e-3)


def test_table_5_2_from_table_5_1():
    printed, ours = table_5_2_from_5_1()
    rows = {r.key: r for r in compare_cells(printed, ours)}
    # coke: 15 / 6.0 = 2.5, printed 2.3 (an error); iron ore 0.28 / 0.13 = 2.15 rounds to 2.2
    assert ours["Coke"] == pytest.approx(2.5) and not rows["Coke"].ok
    assert round(ours["Iron ore"], 1) == 2.2
    assert all(r.ok for m, r in rows.items() if m not in ("Coke", "Iron ore"))


def test_pcb_polynomial_6_3_and_6_4():
    # (6.4) is -d(6.3)/dt: 10.97 - 5.1728 t + 5.202 t^2 - 0.224 t^3 [m^3/hr], t in hr
    for t_hr in (0.0, 1.0, 2.5, 3.4):
        q = 10.97 - 5.1728 * t_hr + 5.202 * t_hr**2 - 0.224 * t_hr**3
        assert pcb_discharge_rate_m3_s(t_hr * 3600) * 3600 == pytest.approx(q, rel=1e-12)
    # numerical derivative of (6.3) in SI
    t = 5000.0
    dq = (pcb_remaining_volume_m3(t + 1) - pcb_remaining_volume_m3(t - 1)) / 2
    assert -dq == pytest.approx(pcb_discharge_rate_m3_s(t), rel=1e-6)
    checks = {r.what[:20]: r for r in pcb_volume_checks()}
    # (6.3) at t = 0 is the silo's content pi 2.1^2 6.35 = 87.98 m^3 within 0.3 %
    assert abs(checks["initial volume pi R^"].diff_pct) < 0.3
    # but it leaves 15.5 m^3 at 3.5 hr where the text says 17.6 m^3: documented
    assert checks["remaining at the end"].ours == pytest.approx(15.55, abs=0.01)


def test_inverse_tables():
    t82, t83, t84 = (load_inverse_table(n) for n in ("8.2", "8.3", "8.4"))
    # (8.17): the r0 = 100 mm solution at 10 s
    row = int(np.argmin(abs(t82["r0_m"] - 0.100)))
    assert 1000 * t82["optimum"][row] == pytest.approx([18.8, 100.0, 100.0, 99.9, 99.9, 81.1, 62.0])
    # (8.24) is Table 8.4's x1 column
    v = [21.4, 21.4, 21.3, 21.3, 20.8, 20.1, 20.1, 19.6, 19.2, 18.8, 17.5, 15.8, 12.0, 9.4, 7.7]
    assert 1000 * t84["optimum"][:, 0] == pytest.approx(v)
    # the documented correction: every initial design follows (8.9) r_k = r0 sqrt(z_k/z0)
    z = np.array([5, 4, 3, 2, 1]) / 6
    expect = 1000 * t84["r0_m"][:, None] * np.sqrt(z)[None, :]
    got = 1000 * t84["initial"][:, 1:]
    off = np.argwhere(abs(got - expect) > 0.11)
    # ... but one cell, documented and kept: r0 = 20 mm, level 3, printed 14.4 for 14.1 mm
    assert off.tolist() == [[1, 2]] and got[1, 2] == pytest.approx(14.4)
    assert math.isnan(t84["iterations"][-1]) and t83["optimum"].shape == (5, 6)
