"""Test PCB (the full-scale silo, Chapter 4): the FCB readings of 4.5.2.3 reproduced.

Sources: Zhang (1997) 4.5.2.3 (largest adjacent-ring differences 3.28 hr at level 1 between
rings 2 and 3, 2.22 and 1.93 hr at levels 2 and 3 between rings 3 and 4; CoV peaks at
r = 0.921 m at levels 4, 5 and 6), Table 4.2 as transcribed.
"""

import numpy as np
import pytest

from analysis.core.geometry import geometry_from_header
from analysis.methods.fcb_cov import cov_peak
from analysis.methods.fcb_jump import jump_rule
from analysis.thesis.tables import load_table_4_2, thesis_facts


@pytest.fixture(scope="module")
def pcb():
    t = load_table_4_2()
    return t.select(np.isfinite(t.residence_s))  # detected markers only (report, 4.4)


def test_jump_rule_levels_1_to_3(pcb):
    jr = jump_rule(pcb, thesis_facts()["full_scale_silo"]["discharge_time_s"])
    rings = [0.092, 0.466, 0.921, 1.381, 1.84]
    assert (jr.inner_m["radial"][0], jr.outer_m["radial"][0]) == (rings[1], rings[2])
    for k in (1, 2):
        assert (jr.inner_m["radial"][k], jr.outer_m["radial"][k]) == (rings[2], rings[3])

    # the ring means give the thesis's differences within 0.01 hr (its rounding)
    def mean(lv, ring):
        m = (pcb.level == lv) & (pcb.ring == ring)
        return pcb.residence_s[m].mean() / 3600

    assert mean(1, 3) - mean(1, 2) == pytest.approx(3.28, abs=0.01)
    assert mean(2, 4) - mean(2, 3) == pytest.approx(2.22, abs=0.01)
    assert mean(3, 4) - mean(3, 3) == pytest.approx(1.93, abs=0.01)


def test_cov_peaks_levels_4_to_6(pcb):
    peaks = cov_peak(pcb).peak_m["radial"]
    assert peaks[3:6] == pytest.approx([0.921] * 3)


def test_geometry_is_the_full_cylinder(pcb):
    g = geometry_from_header(pcb.geometry)
    assert g.kind == "axisymmetric" and g.radius_m == 2.1 and g.outlet_diameter_m == 0.48
    # its level fill holds what (6.3) starts from: pi 2.1^2 6.35 = 87.98 m^3 (88.2 in (6.3))
    from analysis.methods.dilation import fill_volume

    assert fill_volume(g, 6.35) == pytest.approx(88.2, rel=0.003)
