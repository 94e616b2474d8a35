"""The simulator end to end on the tiny scenario: physics sanity, logging, determinism."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from dem.simulation import Simulation
from silo_io.residence_table import read_table
from silo_io.run_log import read_run
from silo_io.scenario_toml import load_scenario

SUMMARY_KEYS = (
    "particles_filled",
    "particles_discharged",
    "particles_remaining",
    "discharge_time_s",
    "discharge_rate_particles_per_s",
    "angle_of_repose_deg",
    "wall_time_s",
    "sim_steps",
)


def test_cli_writes_the_three_outputs(tiny_run):
    out, status = tiny_run
    assert status == 0
    summary = json.loads((out / "summary.json").read_text())
    for k in SUMMARY_KEYS:
        assert k in summary and summary[k] is not None
    # conservation at the end: filled = discharged + remaining
    assert (
        summary["particles_filled"]
        == summary["particles_discharged"] + summary["particles_remaining"]
    )
    table = read_table(out / "residence_times.csv")
    assert len(table) == 88 and table.geometry["kind"] == "planar"
    png = (out / "run.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000  # the overview figure
    # tracers in the dead zone never leave: empty cells, not numbers
    assert np.isnan(table.residence_s).any() and np.isfinite(table.residence_s).any()


def test_mcap_matches_outputs(tiny_run):
    """The log holds every exit, and tracer exits agree with the residence-time table."""
    out, _ = tiny_run
    log = read_run(out / "run.mcap")
    summary = json.loads((out / "summary.json").read_text())
    assert log.complete and log.summary is not None
    assert log.scenario["name"] == "tiny" and "[geometry]" in log.scenario_toml
    assert len(log.exits["id"]) == summary["particles_discharged"]
    assert len(np.unique(log.exits["id"])) == len(log.exits["id"])  # nobody leaves twice
    table = read_table(out / "residence_times.csv")
    by_label = dict(zip(log.exits["tracer"], log.exits["t_s"]))
    for tr in log.tracers:
        row = (table.level == tr["level"]) & (table.tracer == tr["tracer"])
        t = table.residence_s[row][0]
        if tr["label"] in by_label:
            assert t == pytest.approx(by_label[tr["label"]], abs=1e-9)
        else:
            assert np.isnan(t)


def test_mass_conservation_every_frame(tiny_run):
    """filled = discharged + remaining at every logged frame, and the particle cloud agrees."""
    out, _ = tiny_run
    log = read_run(out / "run.mcap", fields=False)
    assert len(log.discharge) == len(log.particles) > 10
    exit_t = np.sort(log.exits["t_s"])
    for rec, cloud in zip(log.discharge, log.particles):
        assert rec["filled"] == rec["discharged"] + rec["remaining"]
        assert rec["remaining"] == len(cloud["id"])
        assert rec["discharged"] == np.searchsorted(exit_t, rec["t_s"], side="right")


def test_steady_discharge(tiny_run):
    """Exited count linear in time over the middle 80 % of the flow (R^2 >= 0.98): the
    rate does not depend on the falling fill height (Beverloo's premise, issue 2 item 8)."""
    out, _ = tiny_run
    log = read_run(out / "run.mcap", particles=False, fields=False)
    t = np.sort(log.exits["t_s"])
    n = len(t)
    a, b = int(0.1 * n), int(0.9 * n)
    r = np.corrcoef(t[a:b], np.arange(a, b))[0, 1]
    assert r**2 >= 0.98


def test_funnel_flow_dead_zone_at_target_repose():
    """The flow stops and leaves a dead zone whose angle of repose, averaged over six
    independent fills (the thesis's own repose angle is a mean of three measurements,
    3.3.3), is within +-3 deg of the scenario's stated target.

    The target was calibrated on 18 other fills (seeds 1-8, 11-16, 21-24: 33.5 +- 2.4 deg,
    docs/calibration.md); the mean of six fills scatters by about 1.0 deg around it."""
    s = load_scenario("tiny")
    angles, remaining = [], []
    for seed in (31, 32, 33, 34, 35, 36):
        r = Simulation(s.with_seed(seed), progress=False).run(os.devnull)
        angles.append(r.summary.angle_of_repose_deg)
        remaining.append(r.summary.remaining_area_fraction)
        assert r.summary.simulated_time_s < s.discharge.time_limit_s  # stopped by itself
    assert np.mean(angles) == pytest.approx(s.material.angle_of_repose_target_deg, abs=3.0)
    assert all(0.05 < f < 0.5 for f in remaining)  # a real dead zone, not an empty silo


def test_deterministic(tmp_path):
    """Same scenario and seed: identical exit times and ids."""
    s = load_scenario("tiny")
    a = Simulation(s, progress=False).run(tmp_path / "a.mcap")
    b = Simulation(s, progress=False).run(tmp_path / "b.mcap")
    np.testing.assert_array_equal(a.exit_id, b.exit_id)
    np.testing.assert_array_equal(a.exit_t_s, b.exit_t_s)
    c = Simulation(s.with_seed(99), progress=False).run(tmp_path / "c.mcap")
    assert len(c.exit_t_s) != len(a.exit_t_s) or not np.array_equal(c.exit_t_s, a.exit_t_s)


def test_recovery_after_kill(tmp_path):
    """SIGKILL a run mid-discharge: every frame and exit flushed so far reads back."""
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-m", "silo", "run", "tiny", "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    mcap = tmp_path / f".killed.partial-{proc.pid}" / "run.mcap"  # the staging folder
    deadline = time.time() + 60
    try:
        # wait until a good part of the discharge is on disk, then kill without warning
        while time.time() < deadline:
            if mcap.exists() and mcap.stat().st_size > 400_000:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert mcap.exists() and not out.exists()  # --out appears only when the run is whole
    log = read_run(mcap, fields=False)
    assert not log.complete and log.summary is None
    assert log.scenario["name"] == "tiny"
    assert len(log.particles) >= 3 and len(log.exits["id"]) > 0
    # what was read is consistent: each frame's count matches the exits logged before it
    exit_t = np.sort(log.exits["t_s"])
    for rec in log.discharge:
        assert rec["discharged"] == np.searchsorted(exit_t, rec["t_s"], side="right")


def test_concentric_pour_builds_a_central_heap(tmp_path):
    """A central pour leaves the settled surface higher on the centre line than at the walls
    (a heap), where distributed filling leaves it level (issue 2 item 2, filling)."""
    import dataclasses

    s = load_scenario("tiny")
    s = dataclasses.replace(s, filling=dataclasses.replace(s.filling, method="concentric"))
    Simulation(s, progress=False).run(tmp_path / "c.mcap")
    log = read_run(tmp_path / "c.mcap", particles=False, fields=False)
    x, z = np.array(log.surface[0]["x_m"]), np.array(log.surface[0]["z_m"])
    w, d = s.geometry.width_m, s.material.diameter_m
    centre = z[np.abs(x - w / 2) < 0.1 * w].mean()
    walls = z[(x < 3 * d) | (x > w - 3 * d)].mean()
    assert centre > walls + d
    assert log.discharge[0]["filled"] == s.filling.count_for(s.geometry, s.material)


def test_cohesion_steepens_the_dead_zone_through_a_whole_run(tmp_path, tiny_run):
    """Contact cohesion (dem.cohesion) acts in the fill and the discharge of a real run,
    a concentric pour included: at Bo = 2 the tiny silo's dead zone stands steeper than
    without (measured 38.6 against 33.6 deg for a distributed fill; asserted: 3 deg more)
    and the stored scenario carries the Bond number. The run is deterministic: its contact
    forces are summed in the pairs' order, not in pymunk's hash-set order of arbiters."""
    import dataclasses

    out, status = tiny_run
    assert status == 0
    flat = read_run(out / "run.mcap", particles=False, fields=False).summary
    s = load_scenario("tiny")
    s = dataclasses.replace(s, material=dataclasses.replace(s.material, cohesion_bond_number=2.0))
    Simulation(s, progress=False).run(tmp_path / "b.mcap")
    log = read_run(tmp_path / "b.mcap", particles=False, fields=False)
    assert log.resolved_scenario.material.cohesion_bond_number == 2.0
    assert log.summary.angle_of_repose_deg > flat.angle_of_repose_deg + 3.0
    pour = dataclasses.replace(s, filling=dataclasses.replace(s.filling, method="concentric"))
    Simulation(pour, progress=False).run(tmp_path / "p.mcap")
    assert read_run(tmp_path / "p.mcap", particles=False, fields=False).summary is not None


def test_a_cohesive_run_is_deterministic(tmp_path):
    """Two runs of the same cohesive scenario and seed give the same exits to the bit
    (a second run's shapes sit at other addresses, so pymunk's arbiter order differs: the
    contact forces must not depend on it)."""
    import dataclasses

    s = load_scenario("tiny")
    s = dataclasses.replace(
        s,
        material=dataclasses.replace(s.material, cohesion_bond_number=2.0),
        discharge=dataclasses.replace(s.discharge, time_limit_s=0.6),
    )
    a = Simulation(s, progress=False).run(tmp_path / "a.mcap")
    b = Simulation(s, progress=False).run(tmp_path / "b.mcap")
    assert len(a.exit_t_s) > 50
    np.testing.assert_array_equal(a.exit_id, b.exit_id)
    np.testing.assert_array_equal(a.exit_t_s, b.exit_t_s)


def test_feeder_sets_the_discharge_rate(tmp_path):
    """With a feeder below the outlet's free-flow rate the bulk volume discharged follows the
    integral of the prescribed rate q(t) (the full-scale test's varying rate, 6.4)."""
    import dataclasses

    from silo_io.scenario import Feeder

    s = load_scenario("tiny")
    feeder = Feeder(times_s=(0.0, 3.0), rate_m2_per_s=(0.004, 0.010))  # bulk area per second
    s = dataclasses.replace(
        s, discharge=dataclasses.replace(s.discharge, feeder=feeder, time_limit_s=3.0)
    )
    result = Simulation(s, progress=False).run(tmp_path / "f.mcap")
    log = read_run(tmp_path / "f.mcap", particles=False, fields=False)
    phi0 = log.dilation[0]["packing_fraction_initial"]
    for rec in log.discharge[10::10]:
        t = rec["t_s"]
        want = 0.004 * t + 0.5 * (0.010 - 0.004) / 3.0 * t * t  # integral of q
        # one particle of backlog plus discreteness: within 5 % or two particle areas
        got = rec["discharged_area_m2"] / phi0
        assert got == pytest.approx(want, rel=0.05, abs=2 * 8.1e-5 / phi0)

    # the synthetic experiment's discharge record is the same numbers (bulk volume, up to the
    # last exit), and the engineering model's Discharge smoothed from it follows q(t) within
    # 10 % (discreteness: ~40 particles a second) over the middle of the run
    rec = result.table.experiment.discharge_record
    last = max(i for i, r in enumerate(log.discharge) if r["t_s"] <= rec.t_s[-1])
    assert rec.volume_m3[-1] == pytest.approx(
        log.discharge[last]["discharged_area_m2"] / result.summary.packing_fraction_initial,
        rel=1e-9,
    )
    from analysis.models.kinematic_fit import discharge_of

    d = discharge_of(result.table.experiment)
    tt = np.linspace(0.5, 2.5, 5)
    np.testing.assert_allclose(
        d.rate_at(tt) * result.summary.packing_fraction_initial / phi0,
        0.004 + (0.010 - 0.004) / 3.0 * tt,
        rtol=0.10,
    )
