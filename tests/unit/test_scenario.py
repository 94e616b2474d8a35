"""Scenario validation: every bad input of issue 2 item 2 gets a one-line error naming the key."""

import re

import pytest

from silo_io.scenario_toml import (
    ScenarioError,
    builtin_names,
    builtin_text,
    load_scenario,
    parse_scenario,
)

BASE = builtin_text("tiny")


def _with(section: str, key: str, value: str | None, text: str = BASE) -> str:
    """Replace (or with value None, delete) ``key = ...`` inside ``[section]``."""
    out, cur, done = [], None, False
    for line in text.splitlines():
        m = re.match(r"\[(.+)\]", line.strip())
        if m:
            if cur == section and not done and value is not None:
                out.append(f"{key} = {value}")
                done = True
            cur = m.group(1)
        if cur == section and re.match(rf"{re.escape(key)}\s*=", line.strip()):
            if value is not None:
                out.append(f"{key} = {value}")
            done = True
            continue
        out.append(line)
    if cur == section and not done and value is not None:
        out.append(f"{key} = {value}")
    return "\n".join(out) + "\n"


def _error(text: str) -> str:
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(text, where="s.toml")
    msg = str(exc.value)
    assert "\n" not in msg, "errors are one line"
    assert msg.startswith("s.toml: ")
    return msg


def test_shipped_scenarios_all_load():
    names = builtin_names()
    for required in (
        "tiny",
        "model-silo-concentric",
        "model-silo-half-eccentric",
        "model-silo-eccentric",
        "model-silo-shallow",
        "disk-bed-concentric",
        "disk-bed-eccentric",
        "disk-bed-half-eccentric",
        "full-scale-concentric",
        "tall-silo",
        "mass-flow-hopper",
        "thesis-near-w650",
        "thesis-near-w750",
        "thesis-near-w870",
        "thesis-near-w1000",
        "thesis-near-w870-eccentric",
        "thesis-near-w870-half-eccentric",
        "thesis-fill-w870",
    ):
        assert required in names
    for n in names:
        s = load_scenario(n)
        assert s.name == n


def test_resolved_scenario_is_immutable_and_has_thesis_template():
    s = parse_scenario(BASE)
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        s.geometry.width_m = 1.0  # frozen dataclass
    # thesis template: 8 levels x (centre + 5 offsets each side) = 88 tracers
    assert len(s.tracers.tracers(s.geometry)) == 88
    # level 1 at 100/870 of the fill (Sec. 3.2.3)
    assert s.tracers.levels_m[0] == pytest.approx(100 / 870 * s.filling.fill_height_m, rel=1e-6)


@pytest.mark.parametrize(
    "section,key,value,expect",
    [
        (
            "geometry",
            "width_mm",
            "300",
            r"\[geometry\]\.width_mm: unknown key \(wrong unit\?\); expected width_m",
        ),
        ("geometry", "colour", '"red"', r"\[geometry\]\.colour: unknown key"),
        ("geometry", "width_m", '"wide"', r"\[geometry\]\.width_m: expected a number, got 'wide'"),
        ("geometry", "width_m", "0", r"\[geometry\]\.width_m: expected a positive number"),
        ("geometry", "height_m", "-1.0", r"\[geometry\]\.height_m: expected a positive number"),
        ("material", "diameter_m", "0.0", r"\[material\]\.diameter_m: expected a positive number"),
        (
            "material",
            "density_kg_m3",
            "-5",
            r"\[material\]\.density_kg_m3: expected a positive number",
        ),
        (
            "geometry",
            "outlet_width_m",
            "0.5",
            r"\[geometry\]\.outlet_width_m: expected at most width_m",
        ),
        (
            "geometry",
            "outlet_width_m",
            "0.02",
            r"outlet_width_m: expected at least 3 particle diameters",
        ),
        (
            "geometry",
            "outlet_position",
            '"sideways"',
            r"outlet_position: expected one of concentric",
        ),
        (
            "filling",
            "fill_height_m",
            "0.9",
            r"\[filling\]\.fill_height_m: expected the fill .* below the walls",
        ),
        (
            "filling",
            "method",
            '"poured"',
            r"\[filling\]\.method: expected one of 'distributed', 'concentric'",
        ),
        ("numerics", "seed", "1.5", r"\[numerics\]\.seed: expected an integer"),
        ("numerics", "solver_iterations", "true", r"solver_iterations: expected an integer"),
        ("logging", "particles", "1", r"\[logging\]\.particles: expected true or false"),
        ("material", "rolling_resistance", "-0.1", r"rolling_resistance: expected a number >= 0"),
    ],
)
def test_bad_value_names_key(section, key, value, expect):
    assert re.search(expect, _error(_with(section, key, value)))


def test_missing_required_key():
    assert re.search(r"\[geometry\]\.width_m: missing", _error(_with("geometry", "width_m", None)))


def test_fill_height_and_count_exclusive():
    msg = _error(_with("filling", "particle_count", "500"))
    assert "exactly one of fill_height_m or particle_count" in msg


def test_count_fill_above_walls():
    text = _with("filling", "fill_height_m", None)
    msg = _error(_with("filling", "particle_count", "100000", text))
    assert "[filling].particle_count: expected the fill" in msg


def test_tracer_outside_fill():
    text = BASE + '\n[tracers]\ntemplate = "user"\nlevels_m = [0.05, 0.5]\noffsets_m = [0.0, 0.1]\n'
    assert "[tracers].levels_m: expected levels inside the fill" in _error(text)
    text = BASE + '\n[tracers]\ntemplate = "user"\nlevels_m = [0.05]\noffsets_m = [0.0, 0.2]\n'
    assert "[tracers].offsets_m: expected offsets within the walls" in _error(text)


def test_user_template_mirrored():
    text = (
        BASE + '\n[tracers]\ntemplate = "user"\nlevels_m = [0.05, 0.1]\noffsets_m = [0.0, 0.05]\n'
    )
    s = parse_scenario(text)
    assert s.tracers.offsets_m == (-0.05, 0.0, 0.05)
    assert len(s.tracers.tracers(s.geometry)) == 6


def test_feeder_lengths_must_match():
    text = BASE.replace(
        "[discharge]", "[discharge.feeder]\ntimes_s = [0, 1]\nrate_m2_per_s = [0.01]\n\n[discharge]"
    )
    assert "[discharge.feeder].rate_m2_per_s: expected 2 values" in _error(text)


def test_unknown_section_and_bad_toml():
    assert "[top level].extras: unknown key" in _error(BASE + "\n[extras]\na = 1\n")
    assert "not valid TOML" in _error("[scenario\nname=1")


def test_missing_file_and_unknown_builtin(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read scenario file"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ScenarioError, match="no such scenario file or shipped scenario"):
        load_scenario("no-such-scenario")


def test_outlet_positions():
    s = parse_scenario(_with("geometry", "outlet_position", '"fully-eccentric"'))
    assert s.geometry.outlet_left_m == pytest.approx(0.0)
    s = parse_scenario(_with("geometry", "outlet_centre_m", "0.1"))
    assert s.geometry.outlet_centre_m == 0.1 and s.geometry.outlet_position == "custom"
    assert "outlet_centre_m: expected the outlet" in _error(
        _with("geometry", "outlet_centre_m", "0.38")
    )


def test_hopper_tracer_behind_wall():
    text = _with("geometry", "hopper", None) + "\n[geometry.hopper]\nhalf_angle_deg = 20.0\n"
    # the default template has tracers near the walls at the lowest level: behind a 20 deg hopper
    assert "lies behind a hopper wall" in _error(text)


def test_key_reference_page_is_current():
    """docs/scenario_keys.md is what `silo scenarios --keys` prints from the one declaration
    of each key (silo_io.schema): rewrite it with that command when a key changes."""
    from pathlib import Path

    from silo_io.scenario import scenario_key_reference

    page = Path(__file__).parents[2] / "docs" / "scenario_keys.md"
    assert page.read_text() == scenario_key_reference() + "\n"


def test_every_key_read_is_declared_and_documented():
    """Each key a shipped scenario uses has a row in the reference (one declaration: a key
    read but not declared would be missing from the page)."""
    import tomllib

    from silo_io.scenario import scenario_key_reference

    page = scenario_key_reference()
    for name in builtin_names():
        doc = tomllib.loads(builtin_text(name))
        for section, table in doc.items():
            for k, v in table.items():
                if not isinstance(v, dict):
                    assert f"| `{k}` |" in page, f"{name}: [{section}].{k} not in the reference"


def test_resolved_scenario_round_trips_through_json_and_a_log(tiny_run):
    """Scenario -> JSON -> Scenario is the identity for every shipped scenario, and the
    resolved scenario a run log stores reads back as the scenario that ran."""
    import json

    from silo_io.run_log import read_run
    from silo_io.scenario import Scenario
    from silo_io.scenario_toml import load_builtin

    for name in builtin_names():
        s = load_builtin(name)
        assert Scenario.from_dict(json.loads(s.to_json())) == s, name
    out, status = tiny_run
    assert status == 0
    stored = read_run(out / "run.mcap", particles=False, fields=False).scenario
    assert Scenario.from_dict(stored) == load_builtin("tiny").with_seed(stored["numerics"]["seed"])


def test_keys_default_and_limits_come_from_one_declaration():
    """The dataclass default is the TOML default, and a field's limit is what the reader
    enforces (here: friction's default 0.5 and cohesion's upper limit 50)."""
    import dataclasses

    from silo_io.scenario import Material

    fields = {f.name: f for f in dataclasses.fields(Material)}
    assert fields["friction"].default == 0.5
    assert load_scenario_text_without("friction").material.friction == 0.5
    assert fields["cohesion_bond_number"].metadata["key"].hi == 50.0
    msg = _error(_with("material", "cohesion_bond_number", "50.5"))
    assert "[material].cohesion_bond_number: expected a number in [0.0, 50.0], got 50.5" in msg


def load_scenario_text_without(key: str):
    return parse_scenario(_with("material", key, None), where="s.toml")
