"""Bad calibration files (``silo calibrate``)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import tomli_w

from tests.bad_inputs.case import Case
from tests.bad_inputs.scenarios import drop_key, set_key


def _calibration_case(cid: str, edit, expect: str, text: str | bytes | None = None) -> Case:
    def make(tmp: Path):
        f = tmp / "c.toml"
        if text is not None:
            (f.write_bytes if isinstance(text, bytes) else f.write_text)(text)
        else:
            doc = tomllib.loads(
                (Path(__file__).parents[1] / "data" / "calibration-tiny.toml").read_text()
            )
            edit(doc)
            f.write_text(tomli_w.dumps(doc))
        return ["calibrate", str(f), "--out", str(tmp / "cal"), "--quiet", "--cached-only"]

    return Case(f"calibration:{cid}", make, expect)


def calibration_cases() -> list[Case]:
    p = "parameters"
    return [
        _calibration_case(
            "no base",
            drop_key("calibration", "base_scenario"),
            r"\[calibration\]\.base_scenario: missing",
        ),
        _calibration_case(
            "unknown base",
            set_key("calibration", "base_scenario", "nosuch"),
            r"\[calibration\]\.base_scenario: nosuch: no such scenario",
        ),
        _calibration_case(
            "bad sampler",
            set_key("calibration", "sampler", "annealing"),
            r"\[calibration\]\.sampler: expected one of",
        ),
        _calibration_case(
            "low above high",
            lambda d: d[p]["material.friction"].update(low=0.9),
            r"material\.friction.*low",
        ),
        _calibration_case(
            "empty choices",
            lambda d: d[p].__setitem__("material.shape", {"choices": []}),
            r"material\.shape.*choices",
        ),
        _calibration_case(
            "unknown key",
            lambda d: d[p].__setitem__("material.colour", {"low": 0.1, "high": 0.2}),
            r"material\.colour",
        ),
        _calibration_case(
            "bad section",
            lambda d: d[p].__setitem__("physics.g", {"low": 1, "high": 2}),
            r"physics\.g",
        ),
        _calibration_case(
            "zero trials", set_key("proxy", "trials", 0), r"\[proxy\]\.trials: expected"
        ),
        _calibration_case("no seeds", set_key("full", "seeds", []), r"\[full\]\.seeds: expected"),
        _calibration_case(
            "unknown target",
            lambda d: d["targets"].__setitem__("colour", {"tolerance": 1}),
            r"targets.*colour",
        ),
        _calibration_case(
            "negative tolerance",
            lambda d: d["targets"]["repose_deg"].update(tolerance=-2.0),
            r"repose_deg\]\.tolerance: expected",
        ),
        _calibration_case(
            "negative weight",
            lambda d: d["targets"]["repose_deg"].update(weight=-1.0),
            r"repose_deg\]\.weight: expected",
        ),
        _calibration_case(
            "bad override",
            lambda d: d["proxy"]["overrides"].update({"filling.fill_height_m": -1.0}),
            r"fill_height_m",
        ),
        _calibration_case(
            "invalid TOML", None, r"c\.toml: not valid TOML \(Expected", text="[calibration\n"
        ),
        _calibration_case("binary", None, r"cannot read calibration file", text=b"\xff\xfe\x00"),
        _calibration_case(
            "heights not numbers",
            set_key("proxy", "heights_m", ["low"]),
            r"\[proxy\]\.heights_m: expected",
        ),
    ]
