"""The chapter 3-6 methods run unchanged on planar tables written by ``silo run`` (issue 4 item
6), for the concentric tiny scenario and an eccentric variant of it.

What is asserted, and why these bounds: the fits converge and give a kinematic constant
between 0.5 and 20 particle diameters (the DEM's measured B(z) in the model silo is 6-7 d,
docs/performance.md, and granular B is 1.5-8 d in Table 5.2); the fitted engineering model's
residence-time RMS is below a quarter of the discharge time (a model that knew nothing, a
constant time, scores about a third).
"""

import numpy as np
import pytest

from analysis.core.geometry import geometry_from_header
from analysis.methods.fcb_jump import jump_rule
from analysis.models.engineering_model import predict
from analysis.models.kinematic_fcb import fcb_trajectory_type
from analysis.models.kinematic_fit import centre_line_B, fit_engineering_model, model_inputs
from dem.simulation import Simulation
from silo_io.residence_table import read_table
from silo_io.scenario_toml import load_scenario, parse_scenario


@pytest.fixture(scope="session")
def eccentric_table(tmp_path_factory):
    """The tiny scenario with its outlet against the left wall ("fully-eccentric")."""
    from importlib import resources

    text = (resources.files("silo_scenarios") / "tiny.toml").read_text()
    text = text.replace('outlet_position = "concentric"', 'outlet_position = "fully-eccentric"')
    text = text.replace('name = "tiny"', 'name = "tiny-eccentric"')
    s = parse_scenario(text)
    out = tmp_path_factory.mktemp("ecc")
    res = Simulation(s).run(out / "run.mcap", text)
    return res.table


def _check(table):
    g = geometry_from_header(table.geometry)
    d = load_scenario("tiny").material.diameter_m
    assert g.kind == "planar" and table.experiment.discharge_rate_m3_s > 0
    cl, _ = centre_line_B(table, g)
    params, res = fit_engineering_model(table, g)
    assert res.success
    assert 0.5 * d < params["B_m"] < 20 * d and 0.5 * d < cl["B_m"] < 20 * d
    T = table.experiment.discharge_time_s
    assert params["rms_s"] < 0.25 * T
    ok = np.isfinite(table.residence_s)
    naive = np.sqrt(np.mean((table.residence_s[ok] - table.residence_s[ok].mean()) ** 2))
    assert params["rms_s"] < naive
    inputs = model_inputs(table)
    f = fcb_trajectory_type(
        g,
        np.unique(table.z_m),
        B_m=params["B_m"],
        top_layer_m=params["top_layer_m"],
        **vars(inputs),
    )
    assert set(f) == {"left", "right"}
    assert jump_rule(table, T).z_m.size == len(np.unique(table.level))
    return params


def test_concentric_planar_run(tiny_run):
    out, _ = tiny_run
    p = _check(read_table(out / "residence_times.csv"))
    assert p["n"] > 20


def test_eccentric_planar_run(eccentric_table):
    g = geometry_from_header(eccentric_table.geometry)
    assert g.outlet_centre_m < 0.1 * g.width_m  # the outlet is at the left wall
    _check(eccentric_table)
    # the model's paths converge on the eccentric outlet: a particle above it leaves first,
    # farther ones later or not at all (NaN: still inside when the recorded discharge ends)
    inputs = model_inputs(eccentric_table)
    z = float(np.unique(eccentric_table.z_m)[1])
    p = predict(g, [0.0, 0.1, 0.2], [z] * 3, B_m=0.01, top_layer_m=0.02, **vars(inputs))
    t = np.where(np.isfinite(p.residence_s), p.residence_s, np.inf)
    assert np.isfinite(t[0]) and t[0] < t[1] <= t[2]


def test_inverse_formulations_on_planar_runs(tiny_run, eccentric_table):
    """Both inverse formulations run on planar `silo run` tables (issue 5): the stream-tube fan
    converges with its edges inside the walls and carries the rate given; the single path fits
    (its planar failure is the expected failure of tests/unit/analysis/inverse/test_inverse.py)."""
    from analysis.inverse.residence_field import ResidenceField
    from analysis.inverse.single_path import fit_path
    from analysis.inverse.stream_tubes import fit_stream_tubes

    out, _ = tiny_run
    for table in (read_table(out / "residence_times.csv"), eccentric_table):
        g = geometry_from_header(table.geometry)
        T = table.experiment.discharge_time_s
        field = ResidenceField.from_table(table, T, mode="jump")
        q = table.experiment.discharge_rate_m3_s
        fan = fit_stream_tubes(g, field, q, n_tubes=4)
        lo, hi = g.wall_offsets_m
        assert fan.converged and fan.flux.sum() == pytest.approx(q)
        assert np.all(fan.streamlines_m >= lo - 1e-6) and np.all(fan.streamlines_m <= hi + 1e-6)
        assert np.all(fan.speed_m_s > 0)
        z = field.z_m[::-1]
        p = fit_path(g, field, 0.5 * field.s_m[field.s_m > 0].min(), z[:-1] if len(z) > 2 else z)
        assert np.isfinite(p.v_z0) and p.v_z0 > 0


def test_the_fan_bootstrap_interval_is_scored(tiny_run):
    """``score_inverse(fan_bootstrap=N)`` (issue 14 item 2): the same fan and errors as the
    default score, its edges' interval now the bootstrap over markers, scored for coverage
    against every truth definition."""
    from analysis.validation.scorecard import score_inverse
    from analysis.validation.synthetic import MeasurementModel
    from silo.validation import build_table
    from silo_io.run_log import read_run

    out, _ = tiny_run
    log = read_run(out / "run.mcap", particles="first", fields=True)
    table = build_table(str(out), MeasurementModel(), 1, None, log)
    linear = score_inverse(table, log)
    boot = score_inverse(table, log, fan_bootstrap=6)
    assert set(boot.fcb) == set(linear.fcb)
    for defn, e in boot.fcb.items():
        assert e.interval == "bootstrap over markers, 90%"
        assert linear.fcb[defn].interval.startswith("linearised")
        np.testing.assert_array_equal(e.error_m, linear.fcb[defn].error_m)
        assert e.covered_n > 0 and 0.0 <= e.coverage <= 1.0
        assert np.isfinite(e.interval_width_d) and e.interval_width_d > 0
