"""Regime measures on manufactured fields with known answers, and on the tiny run's log."""

import math

import numpy as np
import pytest

from analysis.validation.regime import (
    THESIS_FCB_RADIUS_M,
    THESIS_RATE_RATIO_ECC_CONC,
    Regime,
    gaussian_sigma,
    jammed,
    measure_regime,
    standard_heights,
)
from silo_io.run_log import RunLog, read_run
from tests.summaries import summary


def test_thesis_targets_are_table_3_6_and_section_3_10():
    # Table 3.6, concentric column; §3.10 remark 2: 5.32 and 4.97 x 1e-4 m^3/s
    assert THESIS_FCB_RADIUS_M == (0.0882, 0.1412, 0.1676, 0.1765, 0.1794)
    assert pytest.approx(1.070, abs=5e-4) == THESIS_RATE_RATIO_ECC_CONC
    np.testing.assert_allclose(standard_heights(0.87), [0.1, 0.2, 0.3, 0.4, 0.5], rtol=1e-12)


@pytest.mark.parametrize("B", [0.005, 0.01, 0.03])
def test_effective_B_recovers_the_kinematic_point_sink(B):
    """Planar kinematic point sink: w ~ exp(-x^2 / (4 B z)), variance 2 B z (Nedderman and
    Tuzun 1979); the Gaussian fit gives B back within 2 % on a 2 d grid."""
    z = 0.2
    x = (np.arange(-40, 41) + 0.5) * 0.01
    w = 0.1 / math.sqrt(4 * math.pi * B * z) * np.exp(-(x**2) / (4 * B * z))
    assert gaussian_sigma(x, w) ** 2 / (2 * z) == pytest.approx(B, rel=0.02)


def test_effective_B_is_nan_without_a_peak():
    x = np.linspace(-0.2, 0.2, 21)
    assert math.isnan(gaussian_sigma(x, np.zeros_like(x)))


def _tiny_with_time_limit(limit_s: float) -> dict:
    """The stored (resolved) scenario of a tiny run with a given time limit [s]."""
    import dataclasses

    from silo_io.scenario_toml import load_builtin

    s = load_builtin("tiny")
    s = dataclasses.replace(s, discharge=dataclasses.replace(s.discharge, time_limit_s=limit_s))
    return s.to_dict()


def _log_with_surface(z_over_outlet: float, t_end: float) -> RunLog:
    x = (np.arange(40) + 0.5) * 0.01
    z = np.where(np.abs(x - 0.2) < 0.035, z_over_outlet, 0.1)
    return RunLog(
        scenario=_tiny_with_time_limit(10.0),
        geometry={
            "outlet_centre_m": 0.2,
            "outlet_width_m": 0.07,
            "outlet_left_m": 0.165,
            "outlet_right_m": 0.235,
        },
        surface=[{"x_m": x.tolist(), "z_m": z.tolist()}],
        summary=summary(simulated_time_s=t_end),
    )


def test_jam_is_solid_standing_over_the_outlet_after_the_flow_stopped():
    d = 0.01
    assert jammed(_log_with_surface(0.1, 5.0), d)  # an arch: solid over the outlet
    assert not jammed(_log_with_surface(0.0, 5.0), d)  # emptied down to the heaps
    assert not jammed(_log_with_surface(0.1, 10.0), d)  # stopped by the time limit


def test_regime_of_the_tiny_run_is_consistent_with_its_summary(tiny_run):
    """The tiny disk silo (near mass flow): measures inside their physical ranges, the rate
    the summary's solid rate over the fill's packing fraction, and a JSON round trip."""
    out, _ = tiny_run
    log = read_run(out / "run.mcap", particles=False, fields=True)
    r = measure_regime(log)
    s = log.summary
    assert r.rate_m2_per_s == pytest.approx(
        s.discharge_rate_m2_per_s / s.packing_fraction_initial, rel=1e-12
    )
    assert r.repose_deg == pytest.approx(s.angle_of_repose_deg)
    assert not r.jammed  # 24 tiny fills, no jam (docs/calibration.md)
    assert 0 <= r.stagnant_fraction < 1
    assert 0 < r.regime_number <= 1.0 + 1e-9
    assert r.discharged_fraction == pytest.approx(s.particles_discharged / s.particles_filled)
    # the channel near the floor is narrower than higher up (a converging flow)
    hw = r.fcb_halfwidth_m["displacement"]
    assert hw[0] < hw[-1] + 1e-9
    # the axis speed exceeds the row mean wherever the row is resolved
    ok = np.isfinite(r.axis_over_mean)
    assert ok.any() and np.all(r.axis_over_mean[ok] > 1)
    back = Regime.from_dict(r.to_dict())
    np.testing.assert_allclose(back.fcb_halfwidth_m["displacement"], hw)
    assert back.regime_number == pytest.approx(r.regime_number)


def test_silo_regime_command_writes_table_figure_and_json(tiny_run, tmp_path):
    import json

    from silo.cli import main

    out, _ = tiny_run
    assert main(["regime", str(out / "run.mcap"), "--out", str(tmp_path)]) == 0
    text = (tmp_path / "regime.md").read_text()
    assert "| tiny-seed1 |" in text and "thesis (Table 3.6" in text
    data = json.loads((tmp_path / "regime.json").read_text())
    log = read_run(out / "run.mcap", particles=False, fields=True)
    assert data[0]["regime_number"] == pytest.approx(measure_regime(log).regime_number)
    assert (tmp_path / "regime.png").stat().st_size > 10_000
    assert main(["regime", str(tmp_path / "missing.mcap"), "--out", str(tmp_path)]) == 2


def test_a_run_without_dead_zone_has_a_nan_repose(tiny_run):
    """A hopper leaves no heap: the summary's angle is null, the regime's NaN (no crash)."""
    out, _ = tiny_run
    log = read_run(out / "run.mcap", particles=False, fields=True)
    log.summary = log.summary.replace(angle_of_repose_deg=math.nan)
    assert math.isnan(measure_regime(log).repose_deg)


def test_wall_distances_follow_a_hopper_wall():
    """A 30 deg hopper from a 0.1 m outlet at x = 0.15-0.25 m up to the walls of a 0.4 m silo:
    the left wall is the hopper's below its top (x = 0.15 (1 - z / h)), the vertical wall above."""
    from analysis.validation.regime import wall_distances

    h = 0.15 / math.tan(math.radians(30))
    segs = [((0, 0), (0, 1)), ((0.4, 0), (0.4, 1)), ((0.15, 0), (0, h)), ((0.25, 0), (0.4, h))]
    d = wall_distances(segs, 0.2, 0.4, [0.0, h / 2, 2 * h])
    np.testing.assert_allclose(d, [[0.05, 0.05], [0.125, 0.125], [0.2, 0.2]], atol=1e-12)


def test_B_profile_of_the_tiny_run_and_its_straight_line(tiny_run):
    """The converging zone's B(z): its median is the run's B_eff_converging_m (the same rows),
    it survives the JSON round trip, a regime cached before it was measured reads with an
    empty profile (NaN line), and B_linear recovers B0 (1 + g z) from an exact profile to
    1e-12 (numpy.polyfit on a straight line)."""
    from dataclasses import replace

    out, _ = tiny_run
    r = measure_regime(read_run(out / "run.mcap", particles=False, fields=True))
    assert len(r.B_profile_m) >= 3 and np.all(r.B_profile_m > 0)
    assert float(np.median(r.B_profile_m)) == pytest.approx(r.B_eff_converging_m, rel=1e-12)
    back = Regime.from_dict(r.to_dict())
    np.testing.assert_allclose(back.B_profile_m, r.B_profile_m)
    old = r.to_dict()
    del old["B_profile_z_m"], old["B_profile_m"]
    assert all(math.isnan(v) for v in Regime.from_dict(old).B_linear())
    z = np.linspace(0.02, 0.3, 12)
    line = replace(r, B_profile_z_m=z, B_profile_m=0.00516 * (1 + 2.42 * z))
    b0, g = line.B_linear()
    assert b0 == pytest.approx(0.00516, rel=1e-12) and g == pytest.approx(2.42, rel=1e-12)
