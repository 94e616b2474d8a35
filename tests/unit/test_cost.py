"""No absurd workload starts silently (issue 12 item 3): estimates, refusals, scenario limits."""

import time

import pytest

from dem.cost import MAX_PARTICLE_STEPS_FACTOR, estimate, refusal
from silo.calibration import apply_overrides
from silo_io.scenario_toml import (
    ScenarioError,
    builtin_text,
    default_scenario,
    load_scenario,
    parse_scenario,
)


def _scen(*ov):
    return parse_scenario(apply_overrides(builtin_text("tiny"), list(ov)), where="s.toml")


def test_estimate_counts_particles_steps_and_frames():
    s = load_scenario("tiny")
    c = estimate(s)
    assert c.particles == s.filling.count_for(s.geometry, s.material)
    # settle limit 6 s + discharge limit 40 s at 1 ms
    assert c.steps == round((s.filling.settle_time_limit_s + s.discharge.time_limit_s) / 1e-3)
    assert c.frames == round(s.discharge.time_limit_s * s.logging.frame_rate_hz) + 1


def test_the_shipped_scenarios_are_all_accepted():
    ref = estimate(default_scenario())
    from silo_io.scenario_toml import builtin_names

    for n in builtin_names():
        s = load_scenario(n)
        assert refusal(estimate(s), ref, s.numerics.time_step_s) is None, n


def test_far_beyond_the_machine_is_refused_naming_the_key():
    ref = estimate(default_scenario())
    big = _scen(
        ("geometry.width_m", 40.0), ("geometry.height_m", 40.0), ("filling.fill_height_m", 30.0)
    )
    why = refusal(estimate(big), ref, big.numerics.time_step_s)
    assert why and "times the default scenario's" in why and "[filling].fill_height_m" in why
    assert estimate(big).particle_steps > MAX_PARTICLE_STEPS_FACTOR * ref.particle_steps
    tiny_dt = _scen(("numerics.time_step_s", 5e-6), ("logging.frame_rate_hz", 10.0))
    assert "[numerics].time_step_s" in refusal(estimate(tiny_dt), ref, 5e-6)


def test_silo_run_refuses_in_seconds_and_says_force(tmp_path, capsys):
    from silo.cli import main

    f = tmp_path / "big.toml"
    f.write_text(
        apply_overrides(
            builtin_text("tiny"),
            [
                ("geometry.width_m", 40.0),
                ("geometry.height_m", 40.0),
                ("filling.fill_height_m", 30.0),
            ],
        )
    )
    t0 = time.monotonic()
    assert main(["run", str(f), "--out", str(tmp_path / "o")]) == 2
    assert time.monotonic() - t0 < 20
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("tiny: cost estimate:")
    assert err[-1].startswith(f"silo: error: {f}: refused:") and "--force" in err[-1]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "ov, msg",
    [
        (
            ("logging.frame_rate_hz", 2000.0),
            r"\[logging\]\.frame_rate_hz: expected at most one frame a step",
        ),
        (
            ("filling.fill_height_m", 0.01),
            r"\[filling\]\.fill_height_m: expected a fill of at least 50",
        ),
    ],
)
def test_scenario_limits_are_one_line_errors(ov, msg):
    with pytest.raises(ScenarioError, match=msg):
        _scen(ov)
