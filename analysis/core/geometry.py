"""Silo geometries: one pipeline for planar, axisymmetric and half-cylinder data.

Every inference method takes one of these objects instead of assuming a shape. Each turns

- a flow channel boundary ``c(z)`` (distance from the outlet axis to the boundary at height
  ``z``) into the volume it encloses, :meth:`enclosed_volume`;
- a top-surface profile ``h(s)`` into the volume displaced below an initial level,
  :meth:`displaced_volume`;
- a vertical velocity profile ``w(s)`` across a level into a volume flux, :meth:`flux`;

with ``s`` the horizontal coordinate measured from the outlet axis (``x``, signed, in planar
data; the radius ``r >= 0`` in axisymmetric data). Units: lengths [m], velocities [m/s];
planar "volumes" are per unit depth [m^2] (times ``depth_m`` when one is given) and planar
fluxes [m^2/s], axisymmetric ones [m^3] and [m^3/s].

Integrals use ``scipy.integrate.trapezoid`` over the samples given, so their accuracy is that
of the sampling; see the tests for closed-form checks (cone, cylinder, triangle).

The :class:`Geometry` protocol lists what every method may ask of a geometry; no module
outside this one tests a geometry's class. A new geometry (a hopper, say) is one class here
that implements it.

References: Zhang (1997) Eq. (3.8) (volume within the FCB), Eqs. (5.1)-(5.2) (cone volume).
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from scipy.integrate import trapezoid


def _check(s: np.ndarray, name: str) -> np.ndarray:
    s = np.asarray(s, float)
    if s.ndim != 1 or len(s) < 2:
        raise ValueError(f"{name}: expected a 1-D array of at least 2 samples, got shape {s.shape}")
    if np.any(np.diff(s) <= 0):
        raise ValueError(f"{name}: expected strictly increasing samples")
    return s


@runtime_checkable
class Geometry(Protocol):
    """What a method may ask of a silo geometry (offsets ``s`` from the outlet axis [m]).

    Attributes
    ----------
    kind : the header's name ("planar", "axisymmetric", "half-cylinder")
    coordinates : "cartesian" (``s`` is a signed ``x``; two branches, left and right) or
        "cylindrical" (``s`` is the radius ``r >= 0``; one radial branch)
    branches : branch name -> signed offset of its wall [m]
    wall_offsets_m : (lower, upper) offsets of the walls in the section through the axis [m]
        (cylindrical: ``(-R, R)``)
    outer_wall_m : distance from the axis to the wall that bounds a path or a plot [m]
        (planar: the right wall's offset; cylindrical: ``R``)
    outlet_half_width_m : half the outlet's width or diameter [m]
    scale : what a 2-D integral over the section is multiplied by to give a volume (planar:
        the depth [m]; cylindrical: the share of the full cylinder [-])
    """

    kind: str
    coordinates: str

    @property
    def branches(self) -> dict[str, float]: ...
    @property
    def wall_offsets_m(self) -> tuple[float, float]: ...
    @property
    def outer_wall_m(self) -> float: ...
    @property
    def outlet_half_width_m(self) -> float: ...
    @property
    def scale(self) -> float: ...
    def plan_area_m2(self, z_m: float | None = None) -> float:
        """Cross-section of the silo at a height.

        Parameters
        ----------
        z_m : the height [m] (None: the barrel's, above any hopper)

        Returns
        -------
        float
            the area [m^2] (planar: the width times the depth)
        """

    def perimeter_m(self, z_m: float | None = None) -> float:
        """Wall length around the cross-section at a height.

        Parameters
        ----------
        z_m : the height [m] (None: the barrel's)

        Returns
        -------
        float
            the perimeter [m] (planar: the two side walls, twice the depth)
        """

    def flux_weight(self, s_m) -> np.ndarray:
        """``dA/ds``: the area of a strip of the section per unit offset.

        Parameters
        ----------
        s_m : offsets from the outlet axis [m]

        Returns
        -------
        numpy.ndarray
            [m] at each offset (planar: the depth; cylindrical: ``2 pi |s|`` times the
            share of the cylinder)
        """

    def tube_weight(self, s_m) -> np.ndarray:
        """The metric factor of a stream tube's width.

        Parameters
        ----------
        s_m : offsets from the outlet axis [m]

        Returns
        -------
        numpy.ndarray
            1 (cartesian) or ``|s|`` [m] (cylindrical) at each offset
        """

    def area_between(self, s_lo_m, s_hi_m) -> np.ndarray:
        """Area of the section between two offsets.

        Parameters
        ----------
        s_lo_m, s_hi_m : the inner and outer offsets [m] (arrays broadcast)

        Returns
        -------
        numpy.ndarray
            the area [m^2] (planar: the offsets' difference times the depth)
        """

    def outlet_offsets(self, share) -> np.ndarray:
        """Offsets enclosing a share of a uniform outflow across the outlet.

        Parameters
        ----------
        share : the share(s) of the outflow, from the axis outward [-]

        Returns
        -------
        numpy.ndarray
            the offsets [m]
        """

    def contains(self, s_m, z_m) -> np.ndarray:
        """Whether points lie inside the silo's section (above the floor, between the walls).

        Parameters
        ----------
        s_m, z_m : offsets from the outlet axis and heights [m] (arrays broadcast)

        Returns
        -------
        numpy.ndarray of bool
        """

    def enclosed_volume(self, z_m, left_m, right_m=None) -> float:
        """The volume a boundary encloses, Eq. (3.8).

        Parameters
        ----------
        z_m : heights [m], increasing
        left_m : the boundary's offset at each height [m]: the left branch (planar, signed) or the
            radius (cylindrical)
        right_m : the planar right branch [m] (None: symmetric about the axis)

        Returns
        -------
        float
            [m^3; planar m^2 times the depth]
        """

    def displaced_volume(self, s_m, surface_z_m, initial_z_m: float) -> float:
        """The volume below an initial level and above a top-surface profile.

        Parameters
        ----------
        s_m : the profile's offsets from the axis [m], increasing
        surface_z_m : the surface's height at each [m]
        initial_z_m : the level before discharge [m]

        Returns
        -------
        float
            [m^3; planar m^2 times the depth]
        """

    def flux(self, s_m, w_m_per_s) -> float:
        """The volume flux of a downward-velocity profile across a level.

        Parameters
        ----------
        s_m : offsets from the axis [m], increasing
        w_m_per_s : the downward speed at each [m/s]

        Returns
        -------
        float
            [m^3/s; planar m^2/s times the depth]
        """

    def cone_volume(self, depth_m, angle_deg: float):
        """The volume of a crater below the level: apex on the outlet axis, sides at an angle, clipped
        by the walls (Eq. (5.1)).

        Parameters
        ----------
        depth_m : the crater's depth(s) below the level [m]
        angle_deg : the sides' angle from the horizontal [deg]

        Returns
        -------
        float or numpy.ndarray
            [m^3; planar m^2 times the depth], an array for an array of depths
        """

    def heap_volume(self, angle_deg: float) -> float:
        """The solid below a surface rising at an angle from the outlet axis to the walls (the dead
        zones left at the end of a discharge).

        Parameters
        ----------
        angle_deg : the angle of repose [deg]

        Returns
        -------
        float
            [m^3; planar m^2 times the depth]
        """


@dataclass(frozen=True)
class PlanarGeometry:
    """A planar (2-D) silo of width ``width_m``, walls at x = 0 and x = width, unit depth.

    ``outlet_centre_m`` is the outlet axis in wall coordinates; offsets ``s`` are signed
    distances from it.
    """

    width_m: float
    outlet_centre_m: float
    outlet_width_m: float = 0.0
    depth_m: float = 1.0
    kind: str = "planar"

    coordinates: str = "cartesian"

    @property
    def wall_offsets_m(self) -> tuple[float, float]:
        """Offsets of the left and right walls from the outlet axis [m]."""
        return -self.outlet_centre_m, self.width_m - self.outlet_centre_m

    @property
    def branches(self) -> dict[str, float]:
        lo, hi = self.wall_offsets_m
        return {"left": lo, "right": hi}

    @property
    def outer_wall_m(self) -> float:
        return self.wall_offsets_m[1]

    @property
    def outlet_half_width_m(self) -> float:
        return self.outlet_width_m / 2

    @property
    def scale(self) -> float:
        return self.depth_m

    def plan_area_m2(self, z_m: float | None = None) -> float:
        return self.width_m * self.depth_m

    def perimeter_m(self, z_m: float | None = None) -> float:
        return 2 * self.depth_m  # the two side walls of a unit depth

    def flux_weight(self, s_m) -> np.ndarray:
        return np.full(np.shape(s_m), self.depth_m)

    def tube_weight(self, s_m) -> np.ndarray:
        return np.ones(np.shape(s_m))

    def area_between(self, s_lo_m, s_hi_m) -> np.ndarray:
        return (np.asarray(s_hi_m, float) - np.asarray(s_lo_m, float)) * self.depth_m

    def outlet_offsets(self, share) -> np.ndarray:
        return -self.outlet_width_m / 2 + self.outlet_width_m * np.asarray(share, float)

    def contains(self, s_m, z_m) -> np.ndarray:
        lo, hi = self.wall_offsets_m
        s, z = np.asarray(s_m, float), np.asarray(z_m, float)
        return (s >= lo) & (s <= hi) & (z >= 0)

    def heap_volume(self, angle_deg: float) -> float:
        """Solid below a surface rising at ``angle_deg`` from the outlet axis to each wall
        (the dead zones) [m^2 x depth]."""
        t = math.tan(math.radians(angle_deg))
        return sum(w * w * t / 2 for w in map(abs, self.wall_offsets_m)) * self.depth_m

    def enclosed_volume(self, z_m, left_m, right_m=None) -> float:
        """Area (times depth) between the two branches of a boundary [m^2 x depth].

        ``left_m`` and ``right_m`` are the (signed) offsets of the two branches at each height;
        with ``right_m`` omitted the boundary is symmetric about the axis (``left = -c``,
        ``right = c`` with ``c = left_m``). Branches are clipped to the walls.
        """
        z = _check(z_m, "z_m")
        lo, hi = self.wall_offsets_m
        if right_m is None:
            c = np.asarray(left_m, float)
            left, right = -c, c
        else:
            left, right = np.asarray(left_m, float), np.asarray(right_m, float)
        width = np.clip(right, lo, hi) - np.clip(left, lo, hi)
        return float(trapezoid(np.maximum(width, 0.0), z)) * self.depth_m

    def displaced_volume(self, s_m, surface_z_m, initial_z_m: float) -> float:
        """Volume below the initial level ``initial_z_m`` and above the surface [m^2 x depth]."""
        s = _check(s_m, "s_m")
        drop = np.clip(initial_z_m - np.asarray(surface_z_m, float), 0.0, None)
        return float(trapezoid(drop, s)) * self.depth_m

    def flux(self, s_m, w_m_per_s) -> float:
        """Volume flux of a downward-velocity profile across a level [m^2/s x depth]."""
        s = _check(s_m, "s_m")
        return float(trapezoid(np.asarray(w_m_per_s, float), s)) * self.depth_m

    def cone_volume(self, depth_m, angle_deg: float):
        """Volume of a V-shaped crater of the given depth(s) [m] below the level, apex on the
        outlet axis, sides at ``angle_deg``, clipped by the walls (planar form of Eq. (5.1))
        [m^2 x depth]; an array of depths gives an array."""
        t = math.tan(math.radians(angle_deg))
        depth = np.asarray(depth_m, float)
        total = 0.0
        for wall in self.wall_offsets_m:
            reach = np.minimum(depth / t, abs(wall))  # horizontal reach of this side's slope
            # area of depth - t*s over 0 <= s <= reach
            total = total + depth * reach - t * reach**2 / 2
        return total * self.depth_m


@dataclass(frozen=True)
class AxisymmetricGeometry:
    """A full cylinder of radius ``radius_m`` with a central outlet (offsets are radii)."""

    radius_m: float
    outlet_diameter_m: float = 0.0
    kind: str = "axisymmetric"

    #: the share of the full cylinder this geometry holds (1 here, 1/2 for a half cylinder)
    fraction: float = 1.0
    coordinates: str = "cylindrical"

    @property
    def wall_offsets_m(self) -> tuple[float, float]:
        return -self.radius_m, self.radius_m

    @property
    def branches(self) -> dict[str, float]:
        return {"radial": self.radius_m}

    @property
    def outer_wall_m(self) -> float:
        return self.radius_m

    @property
    def outlet_half_width_m(self) -> float:
        return self.outlet_diameter_m / 2

    @property
    def scale(self) -> float:
        return self.fraction

    def plan_area_m2(self, z_m: float | None = None) -> float:
        return math.pi * self.radius_m**2 * self.fraction

    def perimeter_m(self, z_m: float | None = None) -> float:
        # a half cylinder has its flat diametral wall too
        return 2 * math.pi * self.radius_m * self.fraction + (
            2 * self.radius_m if self.fraction < 1 else 0.0
        )

    def flux_weight(self, s_m) -> np.ndarray:
        return 2 * np.pi * np.abs(np.asarray(s_m, float)) * self.fraction

    def tube_weight(self, s_m) -> np.ndarray:
        return np.abs(np.asarray(s_m, float))

    def area_between(self, s_lo_m, s_hi_m) -> np.ndarray:
        return (
            math.pi
            * self.fraction
            * (np.asarray(s_hi_m, float) ** 2 - np.asarray(s_lo_m, float) ** 2)
        )

    def outlet_offsets(self, share) -> np.ndarray:
        return self.outlet_diameter_m / 2 * np.sqrt(np.asarray(share, float))

    def contains(self, s_m, z_m) -> np.ndarray:
        return (np.abs(np.asarray(s_m, float)) <= self.radius_m) & (np.asarray(z_m, float) >= 0)

    def heap_volume(self, angle_deg: float) -> float:
        """Solid below a cone rising at ``angle_deg`` from the outlet axis to the wall [m^3]."""
        t = math.tan(math.radians(angle_deg))
        return 2 * math.pi * self.radius_m**3 * t / 3 * self.fraction

    def enclosed_volume(self, z_m, left_m, right_m=None) -> float:
        """Volume within a boundary of radius ``left_m(z)`` (``right_m`` must be None: one
        radial branch): ``int pi c^2 dz`` (Eq. (3.8)) [m^3]."""
        if right_m is not None:
            raise ValueError(
                "enclosed_volume: a cylindrical geometry has one radial branch; "
                "expected right_m=None"
            )
        z = _check(z_m, "z_m")
        c = np.clip(np.asarray(left_m, float), 0.0, self.radius_m)
        return float(trapezoid(np.pi * c**2, z)) * self.fraction

    def displaced_volume(self, r_m, surface_z_m, initial_z_m: float) -> float:
        """``int 2 pi r (h0 - h(r)) dr`` [m^3]."""
        r = _check(r_m, "r_m")
        drop = np.clip(initial_z_m - np.asarray(surface_z_m, float), 0.0, None)
        return float(trapezoid(2 * np.pi * r * drop, r)) * self.fraction

    def flux(self, r_m, w_m_per_s) -> float:
        """``int 2 pi r w(r) dr`` [m^3/s]."""
        r = _check(r_m, "r_m")
        return float(trapezoid(2 * np.pi * r * np.asarray(w_m_per_s, float), r)) * self.fraction

    def cone_volume(self, depth_m, angle_deg: float):
        """Inverted cone of the given depth(s) [m] at ``angle_deg``, clipped by the wall
        Eq. (5.1) [m^3]; an array of depths gives an array."""
        t = math.tan(math.radians(angle_deg))
        depth_m = np.asarray(depth_m, float)
        reach = np.minimum(depth_m / t, self.radius_m)
        # int_0^reach 2 pi r (depth - t r) dr
        return (math.pi * depth_m * reach**2 - 2 * math.pi * t * reach**3 / 3) * self.fraction


@dataclass(frozen=True)
class HalfCylinderGeometry(AxisymmetricGeometry):
    """The thesis's model silo: half of a cylinder cut on a diameter (the glass front wall);
    every volume and flux is half the axisymmetric one."""

    kind: str = "half-cylinder"
    fraction: float = 0.5


def header_coordinates(header: dict) -> str:
    """The coordinates of a ``# geometry`` header, read off its kind alone (hand-made tables may
    give no dimensions to build the object).

    Parameters
    ----------
    header : the table's geometry header (:func:`silo_io.residence_table.geometry_dict`)

    Returns
    -------
    str
        "cartesian" for a planar header, "cylindrical" for the others
    """
    return "cartesian" if header.get("kind") == "planar" else "cylindrical"


def geometry_of(table) -> Geometry:
    """The geometry object of a residence-time table's ``# geometry`` header, built once per
    distinct header (the objects are immutable, so every method reading the same table, or a
    table with the same header, shares one).

    Parameters
    ----------
    table : a :class:`~silo_io.residence_table.ResidenceTable`

    Returns
    -------
    Geometry
    """
    return _geometry_cached(json.dumps(table.geometry, sort_keys=True, default=float))


@functools.lru_cache(maxsize=64)
def _geometry_cached(header_json: str) -> Geometry:
    return geometry_from_header(json.loads(header_json))


def geometry_from_header(header: dict):
    """The geometry object a ``# geometry`` header describes.

    Parameters
    ----------
    header : the table's geometry header (:func:`silo_io.residence_table.geometry_dict`):
        ``kind`` and its dimensions [m]

    Returns
    -------
    PlanarGeometry, AxisymmetricGeometry or HalfCylinderGeometry

    Raises
    ------
    ValueError
        one line naming a missing or non-numeric key
    """
    if not isinstance(header, dict):
        raise ValueError(f"geometry header: expected an object, got {type(header).__name__}")
    kind = header.get("kind")

    def num(key, default=None):
        v = header.get(key, default)
        if v is None:
            raise ValueError(f"geometry header ({kind}): missing {key}; expected a number [m]")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ValueError(f"geometry header ({kind}): {key} = {v!r}; expected a number >= 0 [m]")
        return float(v)

    if kind == "planar":
        return PlanarGeometry(num("width_m"), num("outlet_centre_m"), num("outlet_width_m", 0.0))
    if kind == "axisymmetric":
        return AxisymmetricGeometry(num("radius_m"), num("outlet_diameter_m", 0.0))
    if kind == "half-cylinder":
        return HalfCylinderGeometry(num("radius_m"), num("outlet_diameter_m", 0.0))
    raise ValueError(
        f"geometry header: kind: expected planar, axisymmetric or half-cylinder, got {kind!r}"
    )
