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

References: Zhang (1997) eqs. (3.8) (volume within the FCB), (5.1)-(5.2) (cone volume).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import trapezoid


def _check(s: np.ndarray, name: str) -> np.ndarray:
    s = np.asarray(s, float)
    if s.ndim != 1 or len(s) < 2:
        raise ValueError(f"{name}: expected a 1-D array of at least 2 samples, got shape {s.shape}")
    if np.any(np.diff(s) <= 0):
        raise ValueError(f"{name}: expected strictly increasing samples")
    return s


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

    @property
    def wall_offsets_m(self) -> tuple[float, float]:
        """Offsets of the left and right walls from the outlet axis [m]."""
        return -self.outlet_centre_m, self.width_m - self.outlet_centre_m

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

    def cone_volume(self, depth_m: float, angle_deg: float) -> float:
        """Volume of a V-shaped crater of the given depth below the level, apex on the outlet
        axis, sides at ``angle_deg``, clipped by the walls (planar form of (5.1)) [m^2 x depth]."""
        t = math.tan(math.radians(angle_deg))
        total = 0.0
        for wall in self.wall_offsets_m:
            reach = min(depth_m / t, abs(wall))  # horizontal reach of this side's slope
            # area of depth - t*s over 0 <= s <= reach
            total += depth_m * reach - t * reach**2 / 2
        return total * self.depth_m


@dataclass(frozen=True)
class AxisymmetricGeometry:
    """A full cylinder of radius ``radius_m`` with a central outlet (offsets are radii)."""

    radius_m: float
    outlet_diameter_m: float = 0.0
    kind: str = "axisymmetric"

    #: the share of the full cylinder this geometry holds (1 here, 1/2 for a half cylinder)
    fraction: float = 1.0

    def enclosed_volume(self, z_m, radius_m) -> float:
        """Volume within a boundary of radius ``radius_m(z)``: ``int pi c^2 dz`` (3.8) [m^3]."""
        z = _check(z_m, "z_m")
        c = np.clip(np.asarray(radius_m, float), 0.0, self.radius_m)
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

    def cone_volume(self, depth_m: float, angle_deg: float) -> float:
        """Inverted cone of the given depth at ``angle_deg``, clipped by the wall (5.1) [m^3]."""
        t = math.tan(math.radians(angle_deg))
        reach = min(depth_m / t, self.radius_m)
        # int_0^reach 2 pi r (depth - t r) dr
        return (math.pi * depth_m * reach**2 - 2 * math.pi * t * reach**3 / 3) * self.fraction


@dataclass(frozen=True)
class HalfCylinderGeometry(AxisymmetricGeometry):
    """The thesis's model silo: half of a cylinder cut on a diameter (the glass front wall);
    every volume and flux is half the axisymmetric one."""

    kind: str = "half-cylinder"
    fraction: float = 0.5


def geometry_from_header(header: dict):
    """The geometry object described by a residence-time table's ``# geometry`` header
    (:func:`silo_io.residence_table.geometry_dict`); a missing or non-numeric key is a
    one-line ``ValueError`` naming it."""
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
    raise ValueError(f"geometry header: kind: expected planar, axisymmetric or half-cylinder, "
                     f"got {kind!r}")
