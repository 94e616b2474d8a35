"""``silo calibrate``: the calibration file's one-line errors, the loss, and a whole tiny
calibration on a LocalCluster (outputs, cache reuse, a deterministic replay)."""

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from silo.calibration import apply_overrides, loss
from silo.calibration_spec import parse_calibration
from silo_io.scenario_toml import ScenarioError, parse_scenario

DATA = Path(__file__).parent.parent / "data"
TINY = (DATA / "calibration-tiny.toml").read_text()


def _error(text: str) -> str:
    with pytest.raises(ScenarioError) as exc:
        parse_calibration(text, where="c.toml")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("c.toml: ")
    return msg


@pytest.mark.parametrize(
    "old, new, expected",
    [
        ('base_scenario = "tiny"', "", r"\[calibration\]\.base_scenario: missing"),
        (
            "high = 0.5",
            "high = 0.1",
            r"\[parameters\.material\.friction\]\.high: expected high > low",
        ),
        ("[targets.repose_deg]", "[targets.repose]", r"\[targets\.repose\]: unknown target"),
        (
            '[companions.eccentric]\n"geometry.outlet_position" = "fully-eccentric"',
            "",
            r"targets\.rate_ratio: expected a \[companions\.eccentric\] table",
        ),
        ("trials = 2", "trials = 0", r"\[proxy\]\.trials: expected a positive number"),
        ("seeds = [1]\nheights_m", "seeds = [1.5]\nheights_m", r"\[proxy\]\.seeds: expected whole"),
        ("[proxy]", "[proxy]\nrepeats = 3", r"\[proxy\]\.repeats: unknown key"),
        ("sampler_seed = 3", 'sampler = "bogus"', r"\[calibration\]\.sampler: expected one of"),
        (
            "sampler_seed = 3",
            'sampler = "grid"',
            r"\[calibration\]\.sampler: expected \"grid\" only when every",
        ),
    ],
)
def test_bad_calibration_files_get_one_line_errors(old, new, expected):
    assert old in TINY
    assert re.search(expected, _error(TINY.replace(old, new, 1)))


def test_overrides_are_validated_as_scenarios():
    from silo_io.scenario_toml import builtin_text

    text = apply_overrides(builtin_text("tiny"), [("material.friction", 0.7)])
    assert parse_scenario(text).material.friction == 0.7
    with pytest.raises(ScenarioError, match=r"\[material\]\.frction: unknown key"):
        apply_overrides(builtin_text("tiny"), [("material.frction", 0.7)])


def test_a_bad_parameter_key_fails_before_any_run(tmp_path):
    from silo.cli import main

    cfile = tmp_path / "c.toml"
    cfile.write_text(
        TINY.replace('[parameters."material.friction"]', '[parameters."material.frction"]')
    )
    assert main(["calibrate", str(cfile), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert not (tmp_path / "o").exists()


def test_loss_is_the_weighted_sum_of_squared_tolerance_errors():
    from types import SimpleNamespace

    cal = parse_calibration(TINY)
    # the Regime fields the targets read (a Regime's other fields are not used by the loss)
    reg = SimpleNamespace(
        fcb_halfwidth_m={"displacement": [0.06 * 1.25, 0.09 * 0.75]},  # +-1 tolerance
        repose_deg=34.0 + 4.0,
        rate_m2_per_s=0.01,
        jammed=False,
        diameter_m=0.01,
    )
    comp = {"eccentric": SimpleNamespace(rate_m2_per_s=0.01 * (1.0704225352112677 + 0.15))}
    total, parts = loss(cal, reg, comp)
    assert parts == pytest.approx({"fcb_halfwidth": 1.0, "repose_deg": 2.0, "rate_ratio": 1.0})
    assert total == pytest.approx(2.0 * 1 + 1.0 * 4 + 1.0 * 1)
    total_jam, _ = loss(cal, SimpleNamespace(**{**vars(reg), "jammed": True}), comp)
    assert total_jam == pytest.approx(total + cal.jam_penalty)


DIMENSIONLESS = """
[calibration]
name = "dimless"
base_scenario = "tiny"
[parameters."material.friction"]
low = 0.2
high = 0.6
[targets.regime_number]
tolerance = 0.05
[targets.channel_profile]
definition = "mean_speed@0.7"
value = [0.3, 0.5]
tolerance = 0.1
"""


def test_dimensionless_targets_read_the_regime_number_and_the_profile():
    """regime_number: the 1 % half-width over the half width at the middle height, against the
    thesis's 0.61 (analysis.validation.regime.THESIS_REGIME_NUMBER); channel_profile: the
    named definition's half-width over the half width at each height, RMS in tolerances."""
    from analysis.report.regime import _target_value
    from analysis.validation.regime import THESIS_REGIME_NUMBER, Regime

    cal = parse_calibration(DIMENSIONLESS)
    hw = 0.2
    fcb = {
        "relative_speed": np.array([0.1, (THESIS_REGIME_NUMBER + 0.1) * hw, 0.15]),
        "mean_speed@0.7": np.array([(0.3 + 0.1) * hw, (0.5 - 0.2) * hw, 0.1]),
    }
    reg = Regime.from_dict(
        {
            "name": "x",
            "diameter_m": 0.01,
            "fill_height_m": 0.3,
            "z_m": [0.05, 0.1, 0.15],
            "half_width_m": hw,
            "fcb_halfwidth_m": {k: v.tolist() for k, v in fcb.items()},
            "reaches_wall": {},
            "axis_over_mean": [],
            "wall_over_axis": [],
            "B_eff_m": [],
            "B_eff_converging_m": None,
            "stagnant_fraction": None,
            "rate_m2_per_s": None,
            "rate_cov": None,
            "repose_deg": None,
            "jammed": False,
            "discharged_fraction": None,
            "profile_z_m": [],
            "fcb_profile_m": {},
        }
    )
    _, parts = loss(cal, reg)
    assert parts["regime_number"] == pytest.approx(2.0)  # 0.1 over a 0.05 tolerance
    # +1 and -2 tolerances at the two heights the target gives: RMS sqrt(5/2)
    assert parts["channel_profile"] == pytest.approx(np.sqrt(2.5))
    assert "mean_speed@0.7" in _target_value(cal.targets[1])
    with pytest.raises(ScenarioError, match="definition"):
        parse_calibration(DIMENSIONLESS.replace("mean_speed@0.7", "mean_speed@seven"))


def test_tiny_calibration_end_to_end_and_replayed_from_the_cache(tmp_path):
    from silo.cli import main

    cfile = tmp_path / "c.toml"
    cfile.write_text(TINY)
    out = tmp_path / "cal"
    assert main(["calibrate", str(cfile), "--out", str(out), "--quiet"]) == 0
    for f in ("calibration.md", "calibration.json", "regime.png", "best.toml"):
        assert (out / f).stat().st_size > 0, f
    first = json.loads((out / "calibration.json").read_text())
    runs = sorted(p.name for p in (out / "runs").iterdir())
    assert len(runs) == 4  # two proxy points, the full point and its eccentric companion
    # the best point's scenario is the base with the best parameters
    best = parse_scenario((out / "best.toml").read_text())
    assert best.material.friction == pytest.approx(first["best"]["params"]["material.friction"])
    # a rerun replays the seeded search: same points, every run found in the cache
    stamps = {p: (out / "runs" / p / "summary.json").stat().st_mtime_ns for p in runs}
    shutil.copy(out / "calibration.json", tmp_path / "first.json")
    assert main(["calibrate", str(cfile), "--out", str(out), "--quiet"]) == 0
    again = json.loads((out / "calibration.json").read_text())
    assert sorted(p.name for p in (out / "runs").iterdir()) == runs
    assert {p: (out / "runs" / p / "summary.json").stat().st_mtime_ns for p in runs} == stamps
    assert again["proxy"] == first["proxy"] and again["best"]["losses"] == first["best"]["losses"]
    text = (out / "calibration.md").read_text()
    assert "## Best point" in text and "eccentric/base discharge rate" in text
    # --cached-only simulates nothing: the same report from the cache; an empty cache is
    # one line
    assert main(["calibrate", str(cfile), "--out", str(out), "--quiet", "--cached-only"]) == 0
    assert json.loads((out / "calibration.json").read_text())["proxy"] == first["proxy"]
    assert (
        main(
            ["calibrate", str(cfile), "--out", str(tmp_path / "empty"), "--quiet", "--cached-only"]
        )
        == 2
    )


def test_run_key_hashes_the_physics_not_the_wording():
    """A shipped scenario and the calibration point it came from share their runs: the key
    ignores the file read, the description and the material's note, not a parameter."""
    from silo.validation import run_key
    from silo_io.scenario_toml import builtin_text

    base = builtin_text("tiny")
    a = parse_scenario(base, where="a.toml")
    b = parse_scenario(
        apply_overrides(
            base, [("scenario.description", "reworded"), ("material.note", "another note")]
        ),
        where="b",
    )
    c = parse_scenario(apply_overrides(base, [("material.friction", 0.31)]))
    assert run_key(a, 1) == run_key(b, 1) != run_key(c, 1)
    assert run_key(a, 1) != run_key(a, 2) and run_key(a, 1).endswith("-seed1")
    # a key added later (cohesion) is hashed only away from the default that keeps the
    # earlier physics: finished cohesionless runs keep their keys, cohesive ones get new ones
    from silo.validation import HASH_OMIT_AT_DEFAULT

    assert (
        HASH_OMIT_AT_DEFAULT[("material", "cohesion_bond_number")]
        == a.material.cohesion_bond_number
    )
    d = parse_scenario(apply_overrides(base, [("material.cohesion_bond_number", 0.5)]))
    assert run_key(d, 1) != run_key(a, 1)


def test_a_used_up_grid_does_not_end_the_calibration():
    """optuna's GridSampler stops the study once its grid is used up, which raises in ask/tell
    use; the last point must still be stored (a one-point grid calibration crashed so)."""
    import optuna

    from silo.calibration import _tell

    study = optuna.create_study(sampler=optuna.samplers.GridSampler({"x": [1.0]}, seed=1))
    trial = study.ask({"x": optuna.distributions.CategoricalDistribution([1.0])})
    _tell(study, trial, 0.5)
    assert [t.state.name for t in study.trials] == ["COMPLETE"] and study.best_value == 0.5


@pytest.mark.parametrize(
    "path",
    sorted((Path(__file__).resolve().parents[2] / "scenarios" / "calibration").glob("*.toml")),
    ids=lambda p: p.stem,
)
def test_every_shipped_calibration_loads_and_its_points_are_valid_scenarios(path):
    """Each shipped calibration parses, and every stage at the ranges' ends is a valid
    scenario (the pre-flight check `silo calibrate` runs before any cluster starts)."""
    from silo.calibration import _preflight
    from silo.calibration_spec import load_calibration
    from silo_io.scenario_toml import builtin_text

    cal = load_calibration(path)
    _preflight(cal, builtin_text(cal.base_scenario))
    assert cal.parameters and cal.targets
