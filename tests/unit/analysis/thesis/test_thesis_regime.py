"""The thesis on the regime map through its fitted field (analysis.thesis.regime) and the closure
test's arithmetic (analysis.thesis.closure)."""

import math

import numpy as np
import pytest

from analysis.models.kinematic_fcb import fcb_centre_line_fraction
from analysis.thesis.closure import closure_test, level_errors
from analysis.thesis.regime import (
    CONCENTRIC_RATE_M3_S,
    field_contour,
    mean_downward_speed_m_s,
    thesis_geometry,
    thesis_regime_numbers,
    traced_fit,
)
from analysis.validation.regime import THESIS_FCB_RADIUS_M
from silo_io.fcb_definitions import FcbDefinition


def test_mean_downward_speed_is_the_rate_over_the_half_disc():
    """§3.8's 4.97e-4 m^3/s over pi 0.325^2 / 2 = 0.1659 m^2."""
    assert mean_downward_speed_m_s() == pytest.approx(4.97e-4 / (math.pi * 0.325**2 / 2))


def test_relative_contour_matches_watson_and_rotters_definition():
    """The 1 % contour of the speed magnitude is the 1 % contour of the downward speed of
    ``fcb_centre_line_fraction`` to within a millimetre (u is small where w is 1 % of the
    axis's)."""
    z = [0.1, 0.3, 0.5]
    ours = field_contour(FcbDefinition("relative_speed", 0.01), 0.0066, z)
    wr = fcb_centre_line_fraction(thesis_geometry(), z, CONCENTRIC_RATE_M3_S, 0.0066)["radial"]
    np.testing.assert_allclose(ours, wr, atol=2e-3)


def test_a_fixed_speed_fits_table_3_6_better_than_any_share_of_the_axis_speed():
    """The traced FCB stops widening above 0.4 m; a share of the axis speed keeps widening, a
    fixed speed does not (docs/thesis_data.md): at each B the best fixed speed's RMS is below
    the best share's, and it lands within 0.5-1 of the mean downward speed."""
    for B in (0.0066, 0.00703, 0.0084):
        rel = traced_fit("relative_speed", B)
        mean = traced_fit("mean_speed", B)
        assert mean.rms_m < rel.rms_m
        assert 0.5 < mean.value < 1.0
        # the best contour's RMS is what the table says it is
        rms = np.sqrt(np.mean((mean.contour_m - np.array(THESIS_FCB_RADIUS_M)) ** 2))
        assert rms == pytest.approx(mean.rms_m, rel=1e-6)


def test_regime_number_grows_with_B_and_falls_with_the_threshold():
    defs = [FcbDefinition("relative_speed", 0.01), FcbDefinition("relative_speed", 0.05)]
    r = thesis_regime_numbers(defs, (0.0066, 0.0084))
    one, five = r["relative_speed@0.01"], r["relative_speed@0.05"]
    assert one[1] > one[0] and (five < one).all()
    # the semi-infinite bed's sqrt(4 B z ln 100) at z = 0.3 m, B = 6.6 mm: 0.19 m, 0.59 R
    assert one[0] == pytest.approx(math.sqrt(4 * 0.0066 * 0.3 * math.log(100)) / 0.325, abs=0.02)


def _card(name, regime, by_level):
    return {
        "scenario": name,
        "regime_number": {"mean": regime},
        "thresholds": {
            "m": {"by_level": {"mean_speed@0.7": {str(k): v for k, v in by_level.items()}}}
        },
    }


def test_level_errors_interpolate_between_the_bracketing_scenarios():
    cards = [
        _card("narrow", 0.5, {1: [0.0, 0.1, 0.2]}),
        _card("wide", 0.7, {1: [0.2, 0.3, 0.4]}),
        _card("far", 0.95, {1: [5.0]}),
    ]
    errs, sources = level_errors(cards, 0.65)
    assert [s for s, _ in sources] == ["narrow", "wide"]
    assert errs["m"][1].mean == pytest.approx(0.25 * 0.1 + 0.75 * 0.3)
    # outside the range: the nearest alone
    errs, sources = level_errors(cards, 0.2)
    assert sources == [("narrow", 1.0)] and errs["m"][1].mean == pytest.approx(0.1)


def test_closure_corrects_by_the_mean_error_and_scores_the_interval():
    """A method that puts the FCB 0.1 R too far out in DEM, applied to an estimate 0.1 R too
    wide, is corrected exactly; the interval (errors 0.05-0.15 R) holds the truth."""
    R = 0.325
    traced = np.array([0.1, 0.15])
    cards = [_card("s", 0.6, {1: list(np.linspace(0.05, 0.15, 11)), 2: [0.1] * 5})]
    res = closure_test({"m": traced + 0.1 * R}, [0.1, 0.2], traced, R, cards, 0.6)
    c = res.methods["m"]
    np.testing.assert_allclose(c.corrected_m, traced, atol=1e-12)
    assert c.rms_raw_m == pytest.approx(0.1 * R) and c.rms_corrected_m < 1e-12
    assert c.covered.all()


def test_closure_without_usable_scorecards_says_so():
    with pytest.raises(ValueError, match="no scorecard with threshold scores"):
        level_errors([{"scenario": "x"}], 0.6)


def test_observables_of_bdc_match_the_fcb_table():
    """BDC1-3's jump-rule FCB is 90 mm at 100 mm and 150 mm at 200-400 mm
    (docs/thesis_data.md, the FCB table): over R = 325 mm, 0.277 and 0.462."""
    from analysis.thesis.loaders import load_table_3_3
    from analysis.thesis.observables import distances, observables

    obs = observables(load_table_3_3(), 246.0)
    assert obs["fcb/jump rule@1"] == pytest.approx(0.090 / 0.325, abs=1e-3)
    for k in (2, 3, 4):
        assert obs["fcb/jump rule@" + str(k)] == pytest.approx(0.150 / 0.325, abs=1e-3)
    assert math.isnan(obs["fcb/jump rule@5"])  # no jump at 500 mm
    # the centre markers leave first: a few per cent of the discharge at the lower levels
    assert 0 < obs["centre_T@1"] < obs["centre_T@5"] < 0.1
    assert 0 < obs["core_share@3"] < 1
    # a scenario identical to the thesis is at distance 0, one shifted by a spread at 1
    shifted = {k: v + (0.1 if k.startswith("spread") else 0.0) for k, v in obs.items()}
    d = distances(obs, {"same": obs, "shifted": shifted})
    assert d["same"] == 0.0 and d["shifted"] > 0


def test_rings_of_a_planar_template_rank_the_distance_from_the_axis():
    from analysis.thesis.observables import rings
    from silo_io.residence_table import ResidenceTable

    off = np.array([-0.2, -0.1, 0.0, 0.1, 0.2])
    t = ResidenceTable(
        test=np.array(["a"] * 5),
        level=np.ones(5, int),
        z_m=np.full(5, 0.1),
        offset_m=off,
        tracer=np.arange(1, 6),
        residence_s=np.ones(5),
        ring=np.full(5, -1),
    )
    np.testing.assert_array_equal(rings(t), [2, 1, 0, 1, 2])


@pytest.mark.parametrize(
    "centre, kind", [(0.435, "concentric"), (0.054, "fully-eccentric"), (0.2445, "half-eccentric")]
)
def test_a_validations_outlet_is_read_from_its_experiments(tmp_path, centre, kind):
    """The closure keeps concentric scenarios for BDC1-3 and fully eccentric ones for BDE1-2:
    each validation folder's outlet from its synthetic experiments' geometry header."""
    from analysis.report.closure import outlet_of
    from silo_io.residence_table import ResidenceTable, geometry_dict, write_table

    geom = geometry_dict(
        "planar", width_m=0.87, height_m=0.6, outlet_centre_m=centre, outlet_width_m=0.108
    )
    t = ResidenceTable(
        test=np.array(["a"]),
        level=np.ones(1, int),
        z_m=np.full(1, 0.1),
        offset_m=np.zeros(1),
        tracer=np.ones(1, int),
        residence_s=np.ones(1),
        ring=np.full(1, -1),
        geometry=geom,
    )
    d = tmp_path / "v" / "experiments" / "run1"
    d.mkdir(parents=True)
    write_table(t, d / "residence_times.csv")
    assert outlet_of(tmp_path / "v") == kind
    assert outlet_of(tmp_path / "empty") == "unknown"
