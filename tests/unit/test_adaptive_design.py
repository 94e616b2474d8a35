"""The adaptive template (issue 14 item 5): markers spread over the pilot's FCB interval, the
same count a level as the standard template, never beyond the walls."""

import numpy as np

from analysis.methods.fcb_inverted_v import inverted_v
from analysis.methods.intervals import bootstrap_interval
from silo.validation import adaptive_points
from tests.unit.analysis.methods.test_intervals import _noisy_levels


def test_markers_spread_over_the_pilot_interval():
    pilot = _noisy_levels(4, sd_s=0.5)
    geometry = pilot.geometry
    z, s = adaptive_points(pilot, geometry)
    iv = bootstrap_interval(lambda t: inverted_v(t, 20.0), pilot)
    levels = np.unique(pilot.level)
    for i, lv in enumerate(levels):
        zl = float(pilot.z_m[pilot.level == lv][0])
        here = s[np.isclose(z, zl)]
        assert len(here) == len(np.unique(pilot.offset_m[pilot.level == lv]))  # same count
        fine = 0.02 / 3
        for side, sign in (("left", -1), ("right", 1)):
            pts = np.abs(here[np.sign(here) == sign])
            lo, hi = iv.lo_m[side][i], iv.hi_m[side][i]
            assert np.isfinite(lo) and np.isfinite(hi)
            assert (
                pts.min() >= lo - fine - 1e-6 and pts.max() <= hi + fine + 1e-6
            )  # rounded to 1 um
            assert pts.max() - pts.min() >= (hi - lo) - 1e-6  # the whole interval is covered
    assert np.all(np.abs(s) <= 0.15)  # inside the 0.3 m silo around its centre outlet


def test_a_pooled_pilot_keeps_the_standard_count_and_spacing():
    """A sequential pilot (``benchmarks/sequential_pilot.py``): the inverted V on two runs'
    experiments pooled, read at two templates, places the standard template's marker count
    a level (``template``), not the pooled union's, and with ``template`` the pilot's own it
    is the one-pilot design exactly."""
    from dataclasses import replace

    from silo_io.residence_table import ResidenceTable

    pilot = _noisy_levels(4, sd_s=0.5)
    z1, s1 = adaptive_points(pilot, pilot.geometry)
    z2, s2 = adaptive_points(pilot, pilot.geometry, template=pilot)
    np.testing.assert_array_equal(z1, z2)
    np.testing.assert_array_equal(s1, s2)
    shifted = replace(pilot, offset_m=pilot.offset_m + 0.005)  # read at a second template
    pooled = ResidenceTable.concat([pilot, shifted])
    assert len(np.unique(pooled.offset_m)) > len(np.unique(pilot.offset_m))
    z, s = adaptive_points(pooled, pilot.geometry, template=pilot)
    for lv in np.unique(pilot.level):
        zl = float(pilot.z_m[pilot.level == lv][0])
        assert np.sum(np.isclose(z, zl)) == len(np.unique(pilot.offset_m[pilot.level == lv]))
