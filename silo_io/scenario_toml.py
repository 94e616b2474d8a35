"""Scenario files: a scenario's TOML text validated into the typed, immutable
:class:`~silo_io.scenario.Scenario` (the contract, :mod:`silo_io.scenario`), and the
shipped scenarios (the ``silo_scenarios`` package) by name.

Each section is read by its declaration (:mod:`silo_io.schema`); the checks across keys
(outlet against particle size, fill against wall height, the tracer template against the
fill) follow in :func:`_resolve_and_check`. Errors are one line, ``ScenarioError: <file>:
[section].key: <what was expected>``.
"""

from __future__ import annotations

import dataclasses
import math
from importlib import resources
from pathlib import Path

from .scenario import (
    MIN_PARTICLES,
    OUTLET_POSITIONS,
    THESIS_LEVEL_FRACTIONS,
    THESIS_OFFSET_FRACTIONS,
    Discharge,
    Feeder,
    Filling,
    Geometry,
    Logging,
    Material,
    Numerics,
    Scenario,
    TracerTemplate,
)
from .schema import read_fields, read_table
from .toml_section import ScenarioError, Section, parse_top


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file.

    Parameters
    ----------
    path : a file path, or the name of a shipped scenario (``"tiny"``,
        ``"model-silo-concentric"``, ...).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        One line naming the file, the key and what was expected.
    """
    p = Path(path)
    if not p.suffix and not p.exists():
        return load_builtin(str(path))
    try:
        text = p.read_text()
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{path}: not a UTF-8 text file (byte {exc.start}); expected a scenario TOML"
        ) from None
    return parse_scenario(text, where=str(path))


def builtin_names() -> list[str]:
    """The shipped scenarios.

    Returns
    -------
    list of str
        their names, sorted
    """
    return sorted(
        f.name[:-5] for f in resources.files("silo_scenarios").iterdir() if f.name.endswith(".toml")
    )


def builtin_text(name: str) -> str:
    """A shipped scenario's TOML text.

    Parameters
    ----------
    name : its name

    Returns
    -------
    str

    Raises
    ------
    ScenarioError
        naming the shipped scenarios when there is none of that name
    """
    f = resources.files("silo_scenarios") / f"{name}.toml"
    if not f.is_file():
        raise ScenarioError(
            f"{name}: no such scenario file or shipped scenario; "
            f"expected a path or one of {', '.join(builtin_names())}"
        )
    return f.read_text()


def load_builtin(name: str) -> Scenario:
    """A shipped scenario, validated.

    Parameters
    ----------
    name : its name

    Returns
    -------
    Scenario
    """
    return parse_scenario(builtin_text(name), where=f"{name}.toml")


#: The default of ``silo run`` and ``make run``: the calibrated hexagons with a 12 d outlet in
#: an 870 mm silo at 0.42 m fill (6,100 hexagons, 50 s a run here), the scenario nearest the
#: thesis on the regime map (0.61-0.64 against the thesis's 0.61) at the cost of the model
#: silo's lower half (53 s), and without its 7.2 d outlet's arching
#: (docs/thesis_question.md). The full-height ``model-silo-concentric`` takes 20-25 minutes a
#: run on one core, so two repeats and their scoring would not fit ``make run``'s 15 minutes.
DEFAULT_SCENARIO = "thesis-near-w870"


def default_scenario() -> Scenario:
    """The embedded default (:data:`DEFAULT_SCENARIO`).

    Returns
    -------
    Scenario
    """
    return load_builtin(DEFAULT_SCENARIO)


def parse_scenario(text: str, where: str = "<scenario>") -> Scenario:
    """Validate a scenario's TOML text into a :class:`Scenario`.

    Parameters
    ----------
    text : the TOML
    where : the source's name in error messages

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        One line naming the source, the key and what was expected.
    """
    top = parse_top(text, where)

    s = top.sub("scenario") or top.fail("scenario", "missing table")
    head = read_fields(Scenario, s)
    # a name becomes file names (silo.outdir.slug) and the log's title: one printable line
    # with a letter or digit
    name = head["name"]
    if not any(c.isalnum() for c in name) or any(not c.isprintable() for c in name):
        s.fail("name", f"expected a name with letters or digits on one line, got {name!r}")
    s.done()

    scen = Scenario(
        **head,
        geometry=_read_geometry(top.sub("geometry") or top.fail("geometry", "missing table")),
        material=read_table(Material, top.sub("material") or top.fail("material", "missing table")),
        filling=_read_filling(top.sub("filling") or top.fail("filling", "missing table")),
        tracers=_read_tracers(top.sub("tracers"), where),
        discharge=_read_discharge(top.sub("discharge"), where),
        logging=read_table(Logging, top.sub("logging") or Section(where, "logging", {})),
        numerics=read_table(Numerics, top.sub("numerics") or Section(where, "numerics", {})),
        source=where,
    )
    top.done()
    return _resolve_and_check(scen, where)


def _read_geometry(g: Section) -> Geometry:
    v = read_fields(Geometry, g)
    g.done()
    width, outlet_w, pos = v["width_m"], v["outlet_width_m"], v["outlet_position"]
    if v["outlet_centre_m"] is None:
        if pos not in OUTLET_POSITIONS:
            g.fail(
                "outlet_position",
                f"expected one of {', '.join(OUTLET_POSITIONS)} "
                f"(or give outlet_centre_m), got {pos!r}",
            )
        v["outlet_centre_m"] = {
            "concentric": width / 2,
            "half-eccentric": width / 4 + outlet_w / 4,
            "fully-eccentric": outlet_w / 2,
        }[pos]
    else:
        v["outlet_position"] = "custom"
    centre = v["outlet_centre_m"]
    if outlet_w > width:
        g.fail("outlet_width_m", f"expected at most width_m = {width} m, got {outlet_w} m")
    if centre - outlet_w / 2 < -1e-12 or centre + outlet_w / 2 > width + 1e-12:
        g.fail(
            "outlet_centre_m",
            f"expected the outlet [{centre - outlet_w / 2:.4g}, "
            f"{centre + outlet_w / 2:.4g}] m inside the floor [0, {width}] m",
        )
    return Geometry(**v)


def _read_filling(f: Section) -> Filling:
    v = read_fields(Filling, f)
    if (v["fill_height_m"] is None) == (v["particle_count"] is None):
        f.fail("fill_height_m", "expected exactly one of fill_height_m or particle_count")
    f.done()
    return Filling(**v)


def _read_tracers(t: Section | None, where: str) -> TracerTemplate:
    if t is None:
        return TracerTemplate()
    v = read_fields(TracerTemplate, t, only=("kind",))
    if v["kind"] == "user":
        for name in ("levels_m", "offsets_m"):
            if name not in t.table:
                t.fail(name, "missing; expected a list of numbers")
        v |= read_fields(TracerTemplate, t, only=("levels_m", "offsets_m"))
        offsets = v["offsets_m"]
        if all(o >= 0 for o in offsets):  # mirror a half template to both sides
            offsets = tuple(sorted({-o for o in offsets} | set(offsets)))
        if len(set(offsets)) != len(offsets):
            t.fail("offsets_m", "expected distinct offsets")
        v["offsets_m"] = offsets
    t.done()
    return TracerTemplate(**v)


def _read_discharge(d: Section | None, where: str) -> Discharge:
    if d is None:
        d = Section(where, "discharge", {})
    v = read_fields(Discharge, d)
    fd = d.sub("feeder")
    if fd is not None:
        fv = read_fields(Feeder, fd)
        times, rates = fv["times_s"], fv["rate_m2_per_s"]
        if len(times) != len(rates):
            fd.fail(
                "rate_m2_per_s", f"expected {len(times)} values (one per times_s), got {len(rates)}"
            )
        if any(b <= a for a, b in zip(times, times[1:])):
            fd.fail("times_s", "expected strictly increasing times")
        fd.done()
        v["feeder"] = Feeder(**fv)
    d.done()
    return Discharge(**v)


def _resolve_and_check(s: Scenario, where: str) -> Scenario:
    """The scenario with its tracer template resolved, after the checks that need more than
    one key (each failure names its key: :class:`ScenarioError`)."""

    def fail(loc: str, what: str):
        raise ScenarioError(f"{where}: {loc}: {what}")

    fill_h = _check_sizes(s, fail)
    tr = _resolved_tracers(s, fill_h, fail)
    _check_hopper_tracers(s.geometry, tr, fail)
    return dataclasses.replace(s, tracers=tr)


def _check_sizes(s: Scenario, fail) -> float:
    """Outlet, particles, fill, time step and frame rate against each other; returns the
    fill height estimate [m]."""
    g, m, f = s.geometry, s.material, s.filling
    if g.outlet_width_m < 3 * m.diameter_m:
        fail(
            "[geometry].outlet_width_m",
            f"expected at least 3 particle diameters "
            f"({3 * m.diameter_m:.4g} m), got {g.outlet_width_m} m",
        )
    if m.max_diameter_m > g.width_m / 4:
        fail(
            "[material].diameter_m",
            f"expected particles much smaller than the silo "
            f"(largest {m.max_diameter_m:.4g} m > width/4)",
        )
    fill_h = f.height_estimate_m(g, m)
    if fill_h > g.height_m:
        key = "fill_height_m" if f.fill_height_m is not None else "particle_count"
        fail(
            f"[filling].{key}",
            f"expected the fill (about {fill_h:.4g} m) below the walls (height_m = {g.height_m} m)",
        )
    if s.numerics.time_step_s > 0.05 * math.sqrt(m.diameter_m / 9.81) * 10:
        fail(
            "[numerics].time_step_s",
            f"expected a step well below the particle time scale "
            f"sqrt(d/g) = {math.sqrt(m.diameter_m / 9.81):.3g} s, got {s.numerics.time_step_s} s",
        )

    if s.discharge.time_limit_s * s.logging.frame_rate_hz < 2.0:
        # a discharge record (and every truth average) needs two frames at least
        fail(
            "[discharge].time_limit_s",
            f"expected room for at least two frames (>= {2 / s.logging.frame_rate_hz:g} s at "
            f"frame_rate_hz = {s.logging.frame_rate_hz:g}), got {s.discharge.time_limit_s:g} s",
        )
    if s.logging.frame_rate_hz * s.numerics.time_step_s > 1.0:
        fail(
            "[logging].frame_rate_hz",
            f"expected at most one frame a step "
            f"(<= {1 / s.numerics.time_step_s:g} Hz at time_step_s = {s.numerics.time_step_s:g} s), "
            f"got {s.logging.frame_rate_hz:g} Hz",
        )
    n = f.count_for(g, m)
    if n < MIN_PARTICLES:
        key = "fill_height_m" if f.fill_height_m is not None else "particle_count"
        fail(
            f"[filling].{key}",
            f"expected a fill of at least {MIN_PARTICLES} particles, got about {n}",
        )

    return fill_h


def _resolved_tracers(s: Scenario, fill_h: float, fail) -> TracerTemplate:
    """The thesis template scaled to the fill and the silo, or the given levels and offsets
    checked to lie inside them."""
    g, m = s.geometry, s.material
    tr = s.tracers
    if tr.kind == "thesis":
        tr = TracerTemplate(
            kind="thesis",
            levels_m=tuple(round(fr * fill_h, 9) for fr in THESIS_LEVEL_FRACTIONS),
            offsets_m=tuple(
                sorted(
                    {
                        round(sgn * fr * g.width_m / 2, 9)
                        for fr in THESIS_OFFSET_FRACTIONS
                        for sgn in (-1, 1)
                    }
                )
            ),
        )
    else:
        for z in tr.levels_m:
            if z > fill_h:
                fail(
                    "[tracers].levels_m",
                    f"expected levels inside the fill (below about {fill_h:.4g} m), got {z} m",
                )
        for o in tr.offsets_m:
            if abs(o) > g.width_m / 2 - m.diameter_m / 2:
                fail(
                    "[tracers].offsets_m",
                    f"expected offsets within the walls "
                    f"(|offset| < {g.width_m / 2:.4g} m from the centre line), got {o} m",
                )
    return tr


def _check_hopper_tracers(g, tr: TracerTemplate, fail) -> None:
    """No tracer behind a hopper wall."""
    if g.hopper is not None:
        for tracer in tr.tracers(g):
            for (x0, _), (x1, h) in g.hopper_segments():
                # below the hopper wall line: outside the solid
                frac = tracer.z_m / h if h > 0 else 1
                if frac < 1:
                    wall_x = x0 + (x1 - x0) * frac
                    outside = tracer.x_m < wall_x if x1 < x0 else tracer.x_m > wall_x
                    if outside:
                        fail(
                            "[tracers]",
                            f"expected every tracer inside the fill; "
                            f"{tracer.label} at x = {tracer.x_m:.4g} m, z = {tracer.z_m:.4g} m "
                            f"lies behind a hopper wall",
                        )
