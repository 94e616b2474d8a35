"""Bad scenarios (``silo run FILE``): every key of the schema wrong in each way it can be."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from pathlib import Path

import tomli_w

from tests.bad_inputs.case import Case


def _tiny() -> dict:
    from silo_io.scenario_toml import builtin_text

    return tomllib.loads(builtin_text("tiny"))


def _scenario_case(
    cid: str,
    edit: Callable[[dict], None] | None,
    expect: str,
    text: str | bytes | None = None,
    status: int = 2,
) -> Case:
    def make(tmp: Path):
        f = tmp / "s.toml"
        if text is not None:
            (f.write_bytes if isinstance(text, bytes) else f.write_text)(text)
        else:
            doc = _tiny()
            edit(doc)
            f.write_text(tomli_w.dumps(doc))
        return ["run", str(f), "--out", str(tmp / "out"), "--quiet"]

    return Case(f"scenario:{cid}", make, expect, status)


def set_key(section: str, key: str, value):
    def edit(doc):
        doc.setdefault(section, {})[key] = value

    return edit


def drop_key(section: str, key: str | None = None):
    def edit(doc):
        if key is None:
            del doc[section]
        else:
            del doc[section][key]

    return edit


FLOAT_KEYS = {
    "geometry": ["width_m", "height_m", "outlet_width_m", "wall_thickness_m"],
    "material": [
        "diameter_m",
        "polydispersity",
        "density_kg_m3",
        "friction",
        "wall_friction",
        "restitution",
        "rolling_resistance",
        "front_back_friction",
        "front_back_janssen_length_m",
        "angular_damping_per_s",
        "angle_of_repose_target_deg",
    ],
    "filling": [
        "fill_height_m",
        "settle_speed_m_per_s",
        "settle_time_limit_s",
        "pour_rate_particles_per_s",
    ],
    "discharge": ["stop_after_no_exit_s", "time_limit_s"],
    "logging": ["frame_rate_hz", "field_cell_m"],
    "numerics": ["time_step_s", "collision_slop_m"],
}
INT_KEYS = {"material": ["polygon_sides"], "numerics": ["solver_iterations", "seed"]}
CHOICE_KEYS = {
    ("material", "shape"): "sphere",
    ("filling", "method"): "poured",
    ("geometry", "outlet_position"): "left",
    ("tracers", "template"): "random",
}


def scenario_cases() -> list[Case]:
    cases = []
    for sec, keys in FLOAT_KEYS.items():
        for k in keys:
            where = rf"\[{sec}\]\.{k}: expected"
            cases += [
                _scenario_case(f"{sec}.{k}=string", set_key(sec, k, "ten"), where),
                _scenario_case(f"{sec}.{k}=-1", set_key(sec, k, -1.0), where),
                _scenario_case(f"{sec}.{k}=nan", set_key(sec, k, math.nan), where),
                _scenario_case(f"{sec}.{k}=inf", set_key(sec, k, math.inf), where),
            ]
    for sec, keys in INT_KEYS.items():
        for k in keys:
            where = rf"\[{sec}\]\.{k}: expected"
            cases += [
                _scenario_case(f"{sec}.{k}=string", set_key(sec, k, "six"), where),
                _scenario_case(f"{sec}.{k}=2.5", set_key(sec, k, 2.5), where),
                _scenario_case(f"{sec}.{k}=-3", set_key(sec, k, -3), where),
            ]
    for (sec, k), bad in CHOICE_KEYS.items():
        cases.append(
            _scenario_case(
                f"{sec}.{k}={bad}", set_key(sec, k, bad), rf"\[{sec}\]\.{k}: expected one of"
            )
        )
    for sec in (
        "scenario",
        "geometry",
        "material",
        "filling",
        "discharge",
        "logging",
        "numerics",
        "tracers",
    ):
        cases.append(
            _scenario_case(
                f"{sec}.unknown", set_key(sec, "colour", "blue"), rf"\[{sec}\]\.colour: unknown key"
            )
        )
    for sec, k, hint in (("logging", "particles", "expected"), ("logging", "fields", "expected")):
        cases.append(
            _scenario_case(f"{sec}.{k}=yes", set_key(sec, k, "yes"), rf"\[{sec}\]\.{k}: {hint}")
        )
    for sec, k in (
        ("scenario", "name"),
        ("geometry", "width_m"),
        ("material", "diameter_m"),
        ("material", "density_kg_m3"),
        ("material", "angle_of_repose_target_deg"),
    ):
        cases.append(
            _scenario_case(f"missing {sec}.{k}", drop_key(sec, k), rf"\[{sec}\]\.{k}: missing")
        )
    for sec in ("scenario", "geometry", "material", "filling"):
        cases.append(_scenario_case(f"missing [{sec}]", drop_key(sec), rf"{sec}: missing table"))
    cases += [
        _scenario_case("unknown section", set_key("physics", "g", 9.81), r"physics: unknown"),
        _scenario_case(
            "section is a value",
            lambda d: d.__setitem__("geometry", 3),
            r"\[geometry\]: expected a table",
        ),
        _scenario_case(
            "invalid TOML", None, r"s\.toml: not valid TOML \(Expected", text="[scenario\nname=1"
        ),
        _scenario_case("empty file", None, r"scenario: missing table", text=""),
        _scenario_case("binary file", None, r"not a UTF-8 text file", text=b"\x00\xff\xfe\x01"),
        _scenario_case(
            "name empty",
            set_key("scenario", "name", " / "),
            r"\[scenario\]\.name: expected a name with letters",
        ),
        _scenario_case(
            "name newline", set_key("scenario", "name", "a\nb"), r"\[scenario\]\.name: expected"
        ),
        _scenario_case(
            "width in mm",
            lambda d: (d["geometry"].pop("width_m"), d["geometry"].__setitem__("width_mm", 400.0)),
            r"\[geometry\]\.width_mm: wrong unit; expected width_m",
        ),
        _scenario_case(
            "outlet wider than silo",
            set_key("geometry", "outlet_width_m", 0.5),
            r"\[geometry\]\.outlet_width_m: expected",
        ),
        _scenario_case(
            "fill above silo",
            set_key("filling", "fill_height_m", 0.5),
            r"\[filling\]\.fill_height_m: expected",
        ),
        _scenario_case(
            "two sides",
            lambda d: d["material"].update(shape="polygon", polygon_sides=2),
            r"\[material\]\.polygon_sides: expected an integer in \[3, 12\]",
        ),
        _scenario_case(
            "frame rate above step rate",
            set_key("logging", "frame_rate_hz", 5000.0),
            r"\[logging\]\.frame_rate_hz: expected",
        ),
        _scenario_case(
            "discharge shorter than two frames",
            set_key("discharge", "time_limit_s", 0.05),
            r"\[discharge\]\.time_limit_s: expected room for at least two frames",
        ),
        _scenario_case(
            "time step 1e-6",
            set_key("numerics", "time_step_s", 1e-6),
            r"refused: \[numerics\]\.time_step_s = 1e-06 s is below",
        ),
        _scenario_case(
            "time step too long",
            set_key("numerics", "time_step_s", 0.02),
            r"\[numerics\]\.time_step_s: expected",
        ),
        _scenario_case(
            "too few particles",
            set_key("filling", "fill_height_m", 0.005),
            r"\[filling\]\.fill_height_m: expected a fill of at least 50 particles",
        ),
        _scenario_case(
            "height and count",
            set_key("filling", "particle_count", 500),
            r"\[filling\]\.fill_height_m: expected exactly one",
        ),
        _scenario_case(
            "absurd workload",
            lambda d: (
                d["numerics"].update(time_step_s=1e-5) or d["discharge"].update(time_limit_s=1e4)
            ),
            r"refused: .* particle-steps is \d+ times the default",
        ),
        _scenario_case(
            "outlet centre outside",
            lambda d: d["geometry"].update(outlet_position="custom", outlet_centre_m=0.9),
            r"\[geometry\]\.outlet_centre_m: expected",
        ),
    ]
    return cases
