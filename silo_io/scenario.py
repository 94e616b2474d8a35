"""Scenario files: TOML validated on load into immutable, typed objects.

A contract (issue 13 item 3): the simulator (``dem/``) runs a :class:`Scenario` and stores it
resolved in every log; the analyses read it back as the same type
(:attr:`silo_io.run_log.RunLog.resolved_scenario`, :meth:`Scenario.from_dict`).

A scenario describes one planar (2-D, unit depth) silo experiment: geometry, material,
filling, tracer template, discharge, logging and numerics. Every key carries its SI unit in
its name (``width_m``, ``time_step_s``, ``angle_of_repose_target_deg``); nothing is converted
later. A key given in another unit (``width_mm``) is rejected with the name of the SI key.

Coordinates follow ``SPEC.md`` section 2: ``x`` horizontal from the left wall (the silo spans
``0 <= x <= width_m``), ``z`` vertical, up, 0 at the floor. Tracer offsets in the template are
measured from the silo centre line (the thesis's seeding template is fixed to the silo, not to
the outlet); the residence-time table converts them to offsets from the outlet axis.

Outlet positions by name: ``concentric`` (centre line), ``half-eccentric`` (eccentricity
0.5: the outlet centre halfway between the centre line and its fully eccentric position) and
``fully-eccentric`` (outlet edge at the left wall), as in the thesis's BDC, BDH and BDE tests.

Errors are one line, ``ScenarioError: <file>: [section].key: <what was expected>``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .schema import from_plain, key, key_reference, read_fields, read_table
from .toml_section import ScenarioError, Section, parse_top

#: Packing fraction of a settled bed (measured: 0.89-0.91 at 10 solver iterations, with mean
#: overlaps of 4 % of a diameter), used only to turn a fill height
#: into a particle count (and back) before the simulation measures the real packing.
PACKING_FRACTION_ESTIMATE = 0.89

#: The thesis's seeding template (Sec. 3.2.3, Fig. 3.6): levels at z = 100..800 mm in a
#: 870 mm fill, circles at r = 0, 60, ..., 300 mm in a 325 mm radius. Scaled to a scenario
#: as fractions of the fill height and of the half width.
THESIS_LEVEL_FRACTIONS = tuple(z / 870.0 for z in (100, 200, 300, 400, 500, 600, 700, 800))
THESIS_OFFSET_FRACTIONS = tuple(r / 325.0 for r in (0, 60, 120, 180, 240, 300))

OUTLET_POSITIONS = ("concentric", "half-eccentric", "fully-eccentric")

#: The smallest fill that makes a silo run (a few rows across a small outlet).
MIN_PARTICLES = 50


# --------------------------------------------------------------------------- typed objects


@dataclass(frozen=True, kw_only=True)
class Hopper:
    """Straight hopper walls from the outlet edges up to the vertical walls."""

    half_angle_deg: float = key("hopper wall angle from the vertical", unit="deg", lo=1.0, hi=80.0)


@dataclass(frozen=True, kw_only=True)
class Geometry:
    width_m: float = key("silo width, wall to wall", unit="m", positive=True)
    height_m: float = key("height of the vertical walls", unit="m", positive=True)
    outlet_width_m: float = key("outlet width, at most width_m", unit="m", positive=True)
    #: x of the outlet centre line [m] (resolved from outlet_position when not given)
    outlet_centre_m: float | None = key(
        "x of the outlet centre line from the left wall; given, it overrides outlet_position",
        None,
        unit="m",
    )
    outlet_position: str = key(
        "outlet by name (SPEC section 2): `concentric`, `half-eccentric` (eccentricity 0.5) or "
        "`fully-eccentric` (outlet edge at the left wall); `custom` when outlet_centre_m is given",
        "concentric",
    )
    wall_thickness_m: float = key("wall thickness (drawing only)", 0.0, unit="m", nonneg=True)
    hopper: Hopper | None = key("a `[geometry.hopper]` table: straight hopper walls", None)

    @property
    def outlet_left_m(self) -> float:
        return self.outlet_centre_m - self.outlet_width_m / 2

    @property
    def outlet_right_m(self) -> float:
        return self.outlet_centre_m + self.outlet_width_m / 2

    def hopper_segments(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """The hopper walls, from the outlet edges up to the walls.

        Returns
        -------
        list
            ``((x0, z0), (x1, z1))`` segments [m]; empty without a hopper
        """
        if self.hopper is None:
            return []
        t = math.tan(math.radians(self.hopper.half_angle_deg))
        left_h = self.outlet_left_m / t
        right_h = (self.width_m - self.outlet_right_m) / t
        return [
            ((self.outlet_left_m, 0.0), (0.0, left_h)),
            ((self.outlet_right_m, 0.0), (self.width_m, right_h)),
        ]


@dataclass(frozen=True, kw_only=True)
class Material:
    shape: str = key("particle shape", "disk", choices=("disk", "polygon"))
    # checked for disks too: a typo must not wait for a shape
    polygon_sides: int = key("sides of a regular-polygon particle", 6, lo=3, hi=12)
    diameter_m: float = key(
        "mean particle diameter (of the circumscribed disk for a polygon)", unit="m", positive=True
    )
    polydispersity: float = key(
        "half-width of the uniform diameter spread, fraction of the mean", 0.0, lo=0.0, hi=0.9
    )
    density_kg_m3: float = key(
        "solid density; mass per unit depth = density x area", unit="kg/m^3", positive=True
    )
    friction: float = key("particle-particle Coulomb coefficient", 0.5, nonneg=True)
    wall_friction: float = key("particle-wall Coulomb coefficient", 0.2, nonneg=True)
    restitution: float = key("coefficient of restitution", 0.1, lo=0.0, hi=1.0)
    rolling_resistance: float = key(
        "rolling-resistance coefficient mu_r, a torque-limited motor of mu_r R m g a particle "
        "(dem.space.add_rolling_resistance)",
        0.0,
        nonneg=True,
    )
    front_back_friction: float = key(
        "quasi-2-D friction against the front and back walls, a force limit of "
        "front_back_friction x m g on each particle's velocity "
        "(dem.space.add_front_back_friction)",
        0.0,
        lo=0.0,
        hi=1.0,
    )
    front_back_janssen_length_m: float = key(
        "Janssen length of the front/back friction: 0, the limit is mu_fb m g at every depth; "
        "> 0, mu_fb m g (1 - exp(-h / lambda)) at depth h below the local free surface "
        "(dem.space.FrontBackFriction)",
        0.0,
        unit="m",
        nonneg=True,
    )
    cohesion_bond_number: float = key(
        "granular Bond number of the contact cohesion: every particle-particle contact "
        "attracts with Bo m_mean g (dem.cohesion.Cohesion); 0: cohesionless",
        0.0,
        lo=0.0,
        hi=50.0,
    )
    angular_damping_per_s: float = key(
        "angular damping, omega <- omega exp(-c dt) each step", 0.0, unit="1/s", nonneg=True
    )
    angle_of_repose_target_deg: float = key(
        "the angle of repose the material is meant to give (reported beside the measured one)",
        unit="deg",
        lo=0.0,
        hi=89.0,
    )
    note: str = key("where the material's values come from", "")

    @property
    def max_diameter_m(self) -> float:
        return self.diameter_m * (1 + self.polydispersity)

    @property
    def shape_area_factor(self) -> float:
        """Particle area over the area of its circumscribed disk [-] (1 for a disk; a
        regular polygon of circumradius R has area (n/2) R^2 sin(2 pi/n))."""
        if self.shape == "disk":
            return 1.0
        n = self.polygon_sides
        return n * math.sin(2 * math.pi / n) / (2 * math.pi)

    @property
    def mean_area_m2(self) -> float:
        """Mean particle area for uniformly distributed diameters [m^2] (diameter: of the
        circumscribed disk for a polygon)."""
        return (
            math.pi
            * self.diameter_m**2
            / 4
            * (1 + self.polydispersity**2 / 3)
            * self.shape_area_factor
        )


@dataclass(frozen=True, kw_only=True)
class Filling:
    method: str = key(
        "`distributed` (a rain over the whole width, the thesis's reservoir board) or "
        "`concentric` (a pour from a spout over the centre line)",
        "distributed",
        choices=("distributed", "concentric"),
    )
    fill_height_m: float | None = key(
        "level fill height (exactly one of fill_height_m and particle_count)",
        None,
        unit="m",
        positive=True,
    )
    particle_count: int | None = key("number of particles", None, positive=True)
    settle_speed_m_per_s: float = key(
        "settled when the rms particle speed falls below this", 0.005, unit="m/s", positive=True
    )
    settle_time_limit_s: float = key(
        "longest settling (then the run goes on with a warning)", 6.0, unit="s", positive=True
    )
    pour_rate_particles_per_s: float = key(
        "pour rate of a concentric fill", 500.0, unit="1/s", positive=True
    )

    def count_for(self, geometry: Geometry, material: Material) -> int:
        """Particles needed for the fill height (or the count given).

        Parameters
        ----------
        geometry : the scenario's geometry
        material : the scenario's material

        Returns
        -------
        int
        """
        if self.particle_count is not None:
            return self.particle_count
        area = geometry.width_m * self.fill_height_m - _hopper_dead_area(
            geometry, self.fill_height_m
        )
        return int(round(area * PACKING_FRACTION_ESTIMATE / material.mean_area_m2))

    def height_estimate_m(self, geometry: Geometry, material: Material) -> float:
        """The fill height, or the height a count of particles fills to (at the estimated packing).

        Parameters
        ----------
        geometry : the scenario's geometry
        material : the scenario's material

        Returns
        -------
        float
            [m]
        """
        if self.fill_height_m is not None:
            return self.fill_height_m
        area = self.particle_count * material.mean_area_m2 / PACKING_FRACTION_ESTIMATE
        return area / geometry.width_m


@dataclass(frozen=True)
class Tracer:
    level: int  #: 1-based level number, bottom first
    number: int  #: 1-based number within the level, left to right
    ring: int  #: 0 on the centre line, k for the k-th offset magnitude
    z_m: float  #: nominal height [m]
    x_m: float  #: nominal x from the left wall [m]

    @property
    def label(self) -> str:
        return f"L{self.level}T{self.number:02d}"


@dataclass(frozen=True, kw_only=True)
class TracerTemplate:
    kind: str = key(
        "`thesis` (§3.2.3's template scaled to the fill and the silo) or `user`",
        "thesis",
        choices=("thesis", "user"),
        toml="template",
    )
    levels_m: tuple[float, ...] = key(
        "marker levels above the floor (`user` template only)", (), unit="m", nonneg=True
    )
    offsets_m: tuple[float, ...] = key(
        "signed marker offsets from the silo centre line; all >= 0 are mirrored to both sides "
        "(`user` template only)",
        (),
        unit="m",
    )

    def tracers(self, geometry: Geometry) -> tuple[Tracer, ...]:
        """The template's markers: each level times each offset (a ring: an offset's magnitude).

        Parameters
        ----------
        geometry : the scenario's geometry (offsets are from its centre line)

        Returns
        -------
        tuple of Tracer
        """
        mags = sorted({round(abs(o), 12) for o in self.offsets_m})
        out = []
        for li, z in enumerate(self.levels_m, start=1):
            for n, off in enumerate(sorted(self.offsets_m), start=1):
                ring = mags.index(round(abs(off), 12))
                out.append(Tracer(li, n, ring, z, geometry.width_m / 2 + off))
        return tuple(out)


@dataclass(frozen=True, kw_only=True)
class Feeder:
    """A controlled discharge rate, piecewise linear in time since opening."""

    times_s: tuple[float, ...] = key(
        "times since opening, strictly increasing", unit="s", nonneg=True
    )
    rate_m2_per_s: tuple[float, ...] = key(
        "bulk-solid area per unit depth per second, one per time", unit="m^2/s", nonneg=True
    )
    source: str = key("where the feeder's rates come from", "")

    def rate_at(self, t_s: float) -> float:
        """The feeder's rate at a time, constant beyond the table's ends.

        Parameters
        ----------
        t_s : the time since opening [s]

        Returns
        -------
        float
            [m^2/s]
        """
        return float(np.interp(t_s, self.times_s, self.rate_m2_per_s))


@dataclass(frozen=True, kw_only=True)
class Discharge:
    stop_after_no_exit_s: float = key(
        "the flow has stopped when nothing left for this long", 2.0, unit="s", positive=True
    )
    time_limit_s: float = key("longest discharge", 120.0, unit="s", positive=True)
    feeder: Feeder | None = key(
        "a `[discharge.feeder]` table: a controlled rate instead of free discharge", None
    )


@dataclass(frozen=True, kw_only=True)
class Logging:
    frame_rate_hz: float = key("truth frames per simulated second", 10.0, unit="Hz", positive=True)
    particles: bool = key("log every particle in every frame", True)
    fields: bool = key("log the coarse-grained fields in every frame", True)
    field_cell_m: float = key(
        "coarse-graining cell size; 0: two mean diameters", 0.0, unit="m", nonneg=True
    )


@dataclass(frozen=True, kw_only=True)
class Numerics:
    time_step_s: float = key("time step", 1e-3, unit="s", positive=True)
    solver_iterations: int = key("pymunk's contact-solver iterations a step", 10, positive=True)
    collision_slop_m: float = key(
        "pymunk's collision slop; 0: 1 % of the mean diameter", 0.0, unit="m", nonneg=True
    )
    seed: int = key("random seed of the fill and the tracer draw", 1, nonneg=True)


@dataclass(frozen=True, kw_only=True)
class Scenario:
    name: str = key("scenario name (file names, the log's title): one printable line")
    description: str = key("one line on what the scenario is for", "")
    geometry: Geometry
    material: Material
    filling: Filling
    tracers: TracerTemplate = TracerTemplate()
    discharge: Discharge = Discharge()
    logging: Logging = Logging()
    numerics: Numerics = Numerics()
    source: str = ""  #: the file it was read from

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scenario:
        """The scenario from :meth:`to_dict`'s output (e.g. the resolved scenario a log stores); keys
        added since the log was written take their defaults.

        Parameters
        ----------
        data : the plain data

        Returns
        -------
        Scenario
        """
        return from_plain(cls, data)

    def with_seed(self, seed: int) -> Scenario:
        """The same scenario with another seed.

        Parameters
        ----------
        seed : the random seed

        Returns
        -------
        Scenario
        """
        return dataclasses.replace(self, numerics=dataclasses.replace(self.numerics, seed=seed))

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario (every default filled in) as plain data.

        Returns
        -------
        dict
        """
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON (keys sorted), the form a log stores.

        Returns
        -------
        str
        """
        return json.dumps(self.to_dict(), sort_keys=True)

    @property
    def cell_m(self) -> float:
        return self.logging.field_cell_m or 2 * self.material.diameter_m

    @property
    def slop_m(self) -> float:
        return self.numerics.collision_slop_m or 0.01 * self.material.diameter_m


# --------------------------------------------------------------------------- reading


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


#: The default of ``silo run`` and ``make run``: the lower half of the calibrated model silo
#: (0.42 m fill, funnel flow, about 4,600 hexagons, a few minutes a run). The full-height
#: ``model-silo-concentric`` takes 20-25 minutes a run on one core, so two repeats and their
#: scoring would not fit ``make run``'s 15 minutes (docs/calibration.md).
DEFAULT_SCENARIO = "model-silo-shallow"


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


#: The scenario file's sections and the objects they become (the key reference's order).
SECTIONS = (
    ("scenario", Scenario),
    ("geometry", Geometry),
    ("geometry.hopper", Hopper),
    ("material", Material),
    ("filling", Filling),
    ("tracers", TracerTemplate),
    ("discharge", Discharge),
    ("discharge.feeder", Feeder),
    ("logging", Logging),
    ("numerics", Numerics),
)


def scenario_key_reference() -> str:
    """Markdown reference of every scenario key (``docs/scenario_keys.md``, ``silo scenarios
    --keys``), from the one declaration of each (:mod:`silo_io.schema`).

    Returns
    -------
    str
    """
    lines = [
        "# Scenario keys",
        "",
        "Every key of a scenario TOML file, from its one declaration in `silo_io/scenario.py`",
        "(`silo_io.schema`): type, default, SI unit, limits and meaning. Written by",
        "`silo scenarios --keys`; `tests/unit/test_scenario.py` checks this page is current.",
        "Checks across keys (outlet against particle size, fill against wall height, the",
        "tracer template against the fill) are in `silo_io.scenario._resolve_and_check`.",
        "",
    ]
    return "\n".join(lines + key_reference(list(SECTIONS)))


def _hopper_dead_area(g: Geometry, up_to_m: float) -> float:
    """Area below the hopper walls (not available to the solid) up to a height [m^2]."""
    area = 0.0
    for (x0, _), (x1, h) in g.hopper_segments():
        run = abs(x1 - x0)
        hh = min(h, up_to_m)
        # triangle of base `run` at z=0 shrinking linearly to 0 at z=h, cut at hh
        area += run * hh * (1 - hh / (2 * h))
    return area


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
