"""The default scenario end to end (about 5 minutes): marked slow, run with `make test-slow`.

Checks what the tiny silo cannot: that the thesis-proportioned model silo discharges without
an arch jamming its 7.2 d outlet, at a steady rate, and leaves a dead zone at the thesis's
angle of repose (34 deg, 3.3.3) within +-3 deg.
"""

import os

import numpy as np
import pytest

from dem.scenario import default_scenario
from dem.simulation import Simulation


@pytest.mark.slow
def test_default_scenario_discharges_to_its_dead_zone():
    s = default_scenario()
    r = Simulation(s, progress=False).run(os.devnull)
    S = r.summary
    assert S["particles_filled"] == S["particles_discharged"] + S["particles_remaining"]
    # no jam: what stays is the dead zone, two repose triangles of about 0.29 m run at 34 deg
    # (0.057 m^2 of bulk, i.e. 0.057 / (0.65 * 0.85) = 10 % of the fill), not half the silo
    assert 0.05 < S["remaining_area_fraction"] < 0.2
    assert S["discharge_rate_r2"] >= 0.98
    assert S["angle_of_repose_deg"] == pytest.approx(34.0, abs=3.0)
    # the measured kinematic constant exists in the flowing rows and is positive there
    B = np.array([np.nan if b is None else b for b in S["kinematic_B"]["B_m"]], float)
    assert np.nanmedian(B) > 0
