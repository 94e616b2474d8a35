"""The default scenario end to end (about 4 minutes): marked slow, run with `make test-slow`.

Checks what the tiny silo cannot: that the calibrated model silo's lower half (hexagons,
7.2 d outlet) discharges without an arch jamming the outlet, at a steady rate, and leaves a
dead zone of two repose triangles at the thesis's angle of repose (34 deg, §3.3.3) within
+-3 deg, holding the solid those triangles hold.
"""

import math
import os

import numpy as np
import pytest

from dem.simulation import Simulation
from silo_io.scenario_toml import default_scenario


@pytest.mark.slow
def test_default_scenario_discharges_to_its_dead_zone():
    s = default_scenario()
    r = Simulation(s, progress=False).run(os.devnull)
    S = r.summary
    assert S.particles_filled == S.particles_discharged + S.particles_remaining
    assert S.discharge_rate_r2 >= 0.98
    assert S.angle_of_repose_deg == pytest.approx(34.0, abs=3.0)
    # no jam: what stays is the dead zone, two triangles from the outlet edges at the measured
    # angle, as a share of the fill (within 25 %: the heaps' surfaces are not straight lines)
    g = s.geometry
    runs = (g.outlet_left_m, g.width_m - g.outlet_right_m)
    tri = sum(0.5 * L * L * math.tan(math.radians(S.angle_of_repose_deg)) for L in runs)
    assert S.remaining_area_fraction == pytest.approx(tri / (g.width_m * S.fill_height_m), rel=0.25)
    # the measured kinematic constant exists in the flowing rows and is positive there
    B = np.array([np.nan if b is None else b for b in S.kinematic_B.B_m], float)
    assert np.nanmedian(B) > 0
