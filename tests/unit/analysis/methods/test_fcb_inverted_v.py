"""Inverted-V (two-band) FCB: Table 3.6 and a manufactured inverted V."""

import numpy as np
import pytest

from analysis.methods.fcb_inverted_v import classify, inverted_v
from analysis.thesis.loaders import load_table_3_3, load_table_3_6


def test_bdc_within_one_tracer_spacing_of_table_3_6():
    """Issue 3: the inverted-V FCB for BDC within one tracer spacing (60 mm) of Table 3.6."""
    r = inverted_v(load_table_3_3(), total_time_s=246.0)
    t36 = load_table_3_6()
    np.testing.assert_allclose(t36["z_m"], r.z_m[:5])
    assert np.all(np.abs(r.fcb_m["radial"][:5] - t36["concentric_m"]) <= 0.060)
    # the classification is an inverted V: core times rise with height, feeding times fall
    assert r.core_line[1] > 0 > r.feed_line[1]


def test_manufactured_inverted_v_recovered_exactly():
    z = np.repeat([0.1, 0.2, 0.3, 0.4], 5)
    x = np.tile([0.0, 0.05, 0.10, 0.15, 0.20], 4)
    boundary = 0.06 + 0.1 * z  # channel half-width
    core_true = x < boundary
    t = np.where(core_true, 2 + 40 * z, 200 - 300 * z)
    core, cl, fl = classify(z, t, x == 0, x == 0.20)
    np.testing.assert_array_equal(core, core_true)
    assert cl == pytest.approx((2.0, 40.0)) and fl == pytest.approx((200.0, -300.0))


def test_a_level_with_no_markers_on_one_side_has_no_answer_there():
    """A resample (or a damaged template) can leave a side of a level empty: no answer on that
    side, not an IndexError (found by the bootstrap on the full-height model silo)."""
    import numpy as np

    from analysis.methods.fcb_inverted_v import inverted_v
    from silo_io.experiment import Experiment
    from silo_io.residence_table import ResidenceTable, geometry_dict

    rows, k = [], 0
    for lv, z in ((1, 0.1), (2, 0.2)):
        for r in (0.0, 0.02, 0.04, 0.06, 0.08) if lv == 1 else (-0.02, -0.04, -0.06):
            k += 1
            rows.append(
                {
                    "test": "A",
                    "level": lv,
                    "z_m": z,
                    "offset_m": r,
                    "tracer": k,
                    "residence_s": 2.0 + 10 * z if abs(r) < 0.05 else 9.0,
                }
            )
    t = ResidenceTable.from_rows(
        rows,
        geometry=geometry_dict("planar", width_m=0.3, outlet_centre_m=0.15),
        experiment=Experiment(discharge_time_s=20.0),
    )
    res = inverted_v(t, 20.0)
    assert np.isfinite(res.fcb_m["right"][0])
    assert 2 in res.no_answer["right"] or not np.isfinite(res.fcb_m["right"][1])
