"""Jump-rule FCB: the thesis's level-1 statement, Table 3.6, and a planar manufactured case."""

import numpy as np
import pytest

from analysis.methods.fcb_jump import jump_rule
from analysis.thesis.loaders import load_table_3_3, load_table_3_6
from silo_io.residence_table import ResidenceTable, geometry_dict


def test_concentric_level_1_between_circles_1_and_2():
    """3.5.3: at level 1 the centre and Circle 1 left at once, Circle 2 after about 215 s, so
    the FCB lies between r = 60 and 120 mm (total discharge 246 s, jump > 82 s)."""
    r = jump_rule(load_table_3_3(), total_time_s=246.0)
    assert r.inner_m["radial"][0] == pytest.approx(0.060)
    assert r.outer_m["radial"][0] == pytest.approx(0.120)
    # Table 3.6's fully developed FCB radii (88.2, 141.2, 167.6, 176.5 mm at z = 100-400 mm)
    # lie inside the jump-rule intervals at every level where the rule answers
    for k, table_3_6 in enumerate(load_table_3_6()["concentric_m"][:4]):
        assert r.inner_m["radial"][k] <= table_3_6 <= r.outer_m["radial"][k]
    # higher up no neighbours differ by a third of the discharge: no answer (as 3.5.3 says)
    assert r.no_answer["radial"] == [5, 6, 7, 8]


def _planar_table(axis_shift: float) -> ResidenceTable:
    """Tracers every 0.05 m on both sides; inside |x - a| < 0.12 m they leave at 5 s + z,
    outside at 100 s + z; one outer tracer never leaves (a blank)."""
    rows = []
    for level, z in ((1, 0.1), (2, 0.2)):
        for n, x in enumerate(np.arange(-0.2, 0.2001, 0.05), start=1):
            off = float(x) - axis_shift
            t = (5.0 if abs(off) < 0.12 else 100.0) + z
            rows.append(
                {
                    "test": "S",
                    "level": level,
                    "z_m": z,
                    "offset_m": off,
                    "tracer": n,
                    "residence_s": None if (n == 1 and level == 1) else t,
                }
            )
    return ResidenceTable.from_rows(
        rows, geometry=geometry_dict("planar", width_m=0.5, outlet_centre_m=0.25)
    )


def test_planar_branches_and_blank_tracers():
    r = jump_rule(_planar_table(0.0), total_time_s=120.0)
    np.testing.assert_allclose(r.inner_m["left"], [0.10, 0.10])
    np.testing.assert_allclose(r.outer_m["left"], [0.15, 0.15])
    np.testing.assert_allclose(r.fcb_m["right"], [0.125, 0.125])
    assert r.no_answer == {"left": [], "right": []}
    # with a threshold above the jump (95 s), no level answers
    assert jump_rule(_planar_table(0.0), 120.0, fraction=0.9).no_answer["left"] == [1, 2]
