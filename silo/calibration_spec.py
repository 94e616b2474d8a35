"""Calibration files: TOML validated on load into typed immutable objects.

A calibration names a base scenario, the scenario keys it may move (``"material.friction"``:
section and key of the scenario file) with their ranges, the regime targets with tolerances
and weights, and two stages: a cheap proxy stage (the same scenario with proxy overrides,
e.g. a shallow fill, searched by optuna) and a full stage (the best proxy points at full
size, on several seeds, with optional companion runs such as the eccentric outlet).

Errors are one line, ``ScenarioError: <file>: [section].key: <what was expected>``.

Example (``scenarios/calibration/model-silo-funnel.toml``)::

    [calibration]
    name = "model-silo-funnel"
    base_scenario = "model-silo-concentric"

    [parameters."material.friction"]
    low = 0.3
    high = 0.9

    [parameters."material.polygon_sides"]
    choices = [5, 6]

    [proxy]
    trials = 24
    seeds = [1]
    heights_m = [0.1, 0.2]
    overrides = { "filling.fill_height_m" = 0.42 }

    [full]
    keep = 2
    seeds = [1, 2, 3]

    [targets.fcb_halfwidth]
    tolerance = 0.25          # relative, of Table 3.6 by default
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from silo_io.fcb_definitions import SWEEP
from silo_io.toml_section import ScenarioError, Section, parse_top

#: Regime targets a calibration may name, with their defaults: (value, tolerance, weight).
#: Values from the thesis (analysis.validation.regime): Table 3.6, §6.3, §3.3.3, §3.10.
TARGET_KINDS = {
    "fcb_halfwidth": "FCB half-width at the heights, relative tolerance (Table 3.6)",
    "B_over_d": "effective B in the converging zone over the mean diameter (§6.3: 2)",
    "repose_deg": "dead-zone angle [deg] (§3.3.3: 34)",
    "stagnant_fraction": "share of the bed that does not flow [-]",
    "wall_over_axis": "wall/axis downward speed at the heights [-] (funnel flow: 0)",
    "rate_ratio": "companion/base discharge rate (§3.10: eccentric/concentric 1.07)",
    "regime_number": "FCB half-width over the half width at the middle standard height "
    "(0.345 of the fill) [-] (the thesis's fitted field at 1 % of the axis speed: 0.63-0.71)",
    "channel_profile": "FCB half-width over the half width at the standard heights [-] "
    "(Table 3.6 over R = 325 mm: the channel's shape against z / fill)",
}

#: The truth definitions a target may name: the headline three and the threshold sweep's.
TARGET_DEFINITIONS = ("displacement", "relative_speed", "absolute_speed") + tuple(
    d.name for d in SWEEP
)


@dataclass(frozen=True)
class Parameter:
    """One scenario key the calibration moves: a float range (optionally log) or choices."""

    key: str  #: "section.key" of the scenario file
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple = ()


@dataclass(frozen=True)
class Target:
    kind: str  #: one of TARGET_KINDS
    value: Any  #: a number, or a tuple per height (fcb_halfwidth)
    tolerance: float  #: the score's unit: |error| = tolerance costs 1 (relative for fcb_halfwidth)
    weight: float
    #: truth FCB definition (fcb_halfwidth, regime_number, channel_profile)
    definition: str = "displacement"
    companion: str = ""  #: rate_ratio: the companion run's name


@dataclass(frozen=True)
class Stage:
    seeds: tuple[int, ...]
    overrides: tuple[tuple[str, Any], ...]
    heights_m: tuple[float, ...] | None  #: None: the thesis's levels 1-5 scaled to the fill
    trials: int = 0  #: proxy only
    keep: int = 0  #: full only: how many proxy points go to full size


@dataclass(frozen=True)
class Calibration:
    name: str
    base_scenario: str  #: shipped name or path
    parameters: tuple[Parameter, ...]
    targets: tuple[Target, ...]
    proxy: Stage
    full: Stage
    #: name -> overrides of a run made beside each full point (e.g. the eccentric outlet)
    companions: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]
    sampler_seed: int = 0
    jam_penalty: float = 100.0
    source: str = ""
    #: "tpe" (optuna's TPE, the default) or "qmc" (a scrambled Sobol design: space-filling
    #: for a handful of expensive points, where TPE would be random search anyway), or "grid"
    #: (every combination of the parameters' choices, each once: all must have choices)
    sampler: str = "tpe"


def load_calibration(path: str | Path) -> Calibration:
    """Read and validate a calibration TOML file.

    Parameters
    ----------
    path : the file

    Returns
    -------
    Calibration

    Raises
    ------
    ScenarioError
        one line naming the file, the key and what was expected
    """
    p = Path(path)
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read calibration file ({exc})") from None
    return parse_calibration(text, where=str(path))


def _overrides(sec: Section, key: str) -> tuple[tuple[str, Any], ...]:
    sec.used.add(key)
    raw = sec.table.get(key, {})
    if not isinstance(raw, dict):
        sec.fail(key, f'expected a table of "section.key" = value, got {raw!r}')
    for k in raw:
        if k.count(".") < 1:
            sec.fail(key, f'expected keys like "material.friction", got {k!r}')
    return tuple(sorted(raw.items()))


def _stage(sec: Section | None, where: str, name: str, full: bool) -> Stage:
    sec = sec or Section(where, name, {})
    seeds = sec.numbers("seeds", (1, 2, 3) if full else (1,), nonneg=True)
    if any(s != int(s) for s in seeds):
        sec.fail("seeds", f"expected whole numbers, got {list(seeds)}")
    heights = sec.numbers("heights_m", None, nonneg=True)
    st = Stage(
        seeds=tuple(int(s) for s in seeds),
        overrides=_overrides(sec, "overrides"),
        heights_m=heights,
        trials=0 if full else sec.get("trials", int, 16, positive=True),
        keep=sec.get("keep", int, 2, positive=True) if full else 0,
    )
    sec.done()
    return st


def _parameter(key: str, sec: Section) -> Parameter:
    if key.count(".") < 1:
        sec.fail("", f'expected a parameter named "section.key", got {key!r}')
    if "choices" in sec.table:
        sec.used.add("choices")
        ch = sec.table["choices"]
        if not isinstance(ch, list) or not ch:
            sec.fail("choices", f"expected a non-empty list, got {ch!r}")
        p = Parameter(key, choices=tuple(ch))
    else:
        lo = sec.get("low", float)
        hi = sec.get("high", float)
        if not hi > lo:
            sec.fail("high", f"expected high > low = {lo}, got {hi}")
        log = sec.get("log", bool, False)
        if log and lo <= 0:
            sec.fail("low", f"expected low > 0 for a log range, got {lo}")
        p = Parameter(key, lo, hi, log)
    sec.done()
    return p


def _target(kind: str, sec: Section) -> Target:
    from analysis.validation.regime import (
        THESIS_B_OVER_D,
        THESIS_FCB_RADIUS_M,
        THESIS_RATE_RATIO_ECC_CONC,
        THESIS_REGIME_NUMBER,
        THESIS_REPOSE_DEG,
        THESIS_SILO_RADIUS_M,
    )

    if kind not in TARGET_KINDS:
        sec.fail("", f"unknown target; expected one of {', '.join(TARGET_KINDS)}")
    defaults = {
        "fcb_halfwidth": (THESIS_FCB_RADIUS_M, 0.25),
        "B_over_d": (THESIS_B_OVER_D, 1.0),
        "repose_deg": (THESIS_REPOSE_DEG, 2.0),
        "stagnant_fraction": (0.5, 0.2),
        "wall_over_axis": (0.0, 0.05),
        "rate_ratio": (THESIS_RATE_RATIO_ECC_CONC, 0.15),
        "regime_number": (THESIS_REGIME_NUMBER, 0.05),
        "channel_profile": (
            tuple(r / THESIS_SILO_RADIUS_M for r in THESIS_FCB_RADIUS_M),
            0.05,
        ),
    }
    value0, tol0 = defaults[kind]
    if kind == "fcb_halfwidth":
        value = sec.numbers("value_m", tuple(value0), nonneg=True)
    elif kind == "channel_profile":
        value = sec.numbers("value", tuple(value0), nonneg=True)
    else:
        value = sec.get("value", float, float(value0))
    t = Target(
        kind,
        value,
        sec.get("tolerance", float, tol0, positive=True),
        sec.get("weight", float, 1.0, nonneg=True),
        sec.get(
            "definition",
            str,
            "relative_speed" if kind == "regime_number" else "displacement",
            choices=TARGET_DEFINITIONS,
        ),
        sec.get("companion", str, "eccentric" if kind == "rate_ratio" else ""),
    )
    sec.done()
    return t


def parse_calibration(text: str, where: str = "<calibration>") -> Calibration:
    """Validate a calibration's TOML text.

    Parameters
    ----------
    text : the TOML
    where : its source, in error messages

    Returns
    -------
    Calibration

    Raises
    ------
    ScenarioError
        one line naming the source, the key and what was expected
    """
    top = parse_top(text, where)
    c = top.sub("calibration") or top.fail("calibration", "missing table")
    name = c.get("name", str)
    base = c.get("base_scenario", str)
    sampler_seed = c.get("sampler_seed", int, 0, nonneg=True)
    jam = c.get("jam_penalty", float, 100.0, nonneg=True)
    sampler = c.get("sampler", str, "tpe", choices=("tpe", "qmc", "grid"))
    c.done()
    ps = top.sub("parameters") or top.fail("parameters", "missing table; expected at least one")
    params = tuple(_parameter(k, ps.sub(k)) for k in ps.table)
    if not params:
        ps.fail("", "expected at least one parameter")
    ps.done()
    ts = top.sub("targets") or top.fail("targets", "missing table; expected at least one")
    targets = tuple(_target(k, ts.sub(k)) for k in ts.table)
    ts.done()
    proxy = _stage(top.sub("proxy"), where, "proxy", full=False)
    full = _stage(top.sub("full"), where, "full", full=True)
    comp_sec = top.sub("companions")
    companions = ()
    if comp_sec is not None:
        companions = tuple((k, _overrides(comp_sec, k)) for k in sorted(comp_sec.table))
        comp_sec.done()
    if sampler == "grid" and any(not p.choices for p in params):
        c.fail("sampler", 'expected "grid" only when every parameter has choices')
    for t in targets:
        if t.kind == "rate_ratio" and t.companion not in dict(companions):
            top.fail(
                "targets.rate_ratio",
                f"expected a [companions.{t.companion}] table "
                f"(the run whose rate is divided by the base run's)",
            )
    top.done()
    return Calibration(
        name, base, params, targets, proxy, full, companions, sampler_seed, jam, where, sampler
    )
