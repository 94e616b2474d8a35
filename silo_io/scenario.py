"""Scenarios: the immutable, typed objects a scenario TOML file is validated into (the files
are read and checked by :mod:`silo_io.scenario_toml`).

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

Errors (:mod:`silo_io.scenario_toml`) are one line, ``ScenarioError: <file>: [section].key:
<what was expected>``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .schema import from_plain, key, key_reference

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
        "tracer template against the fill) are in `silo_io.scenario_toml._resolve_and_check`.",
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
