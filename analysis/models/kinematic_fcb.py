"""Flow channel boundaries of the kinematic and engineering models (Zhang 1997, 6.4.2).

Three definitions, each per level and per branch (planar: ``left`` and ``right`` of the outlet
axis, offsets signed; axisymmetric: ``radial``):

- :func:`fcb_trajectory_type`: the thesis's own. Particles that reach the outlet on a kinematic
  path are in the core; those the top flow layer catches first (or that never leave) are in
  the feeding zone. At each level the boundary is the outermost start offset, reached from the
  axis without a gap, whose particle leaves on a kinematic path: a grid of start offsets, then
  bisection between the last core and the first feeding particle.
- :func:`fcb_flux_streamline`: Tuzun and Nedderman's streamline inside which a fraction (99 %)
  of the flow passes; for planar data the two streamlines leaving ``(1 - f)/2`` outside on each
  side (each is a streamline: the flux outside it is conserved with height).
- :func:`fcb_centre_line_fraction`: Watson and Rotter's surface where the downward speed is a
  fraction (1 %) of the speed on the outlet axis at that height.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import cumulative_trapezoid

from analysis.models.engineering_model import predict
from analysis.models.kinematic import velocity


def _branches(geometry) -> dict[str, float]:
    """Branch name -> signed offset of its wall."""
    return geometry.branches


def fcb_trajectory_type(
    geometry, z_levels_m, *, n_grid: int = 33, n_bisect: int = 12, **model
) -> dict[str, np.ndarray]:
    """FCB by trajectory type: where the particles of a level stop leaving on a kinematic path.

    Parameters
    ----------
    geometry : the silo
    z_levels_m : heights [m]
    n_grid : start offsets tried across the section at each height
    n_bisect : bisections refining the boundary between two of them
    **model : :func:`~analysis.models.engineering_model.predict`'s keyword arguments

    Returns
    -------
    dict of str to numpy.ndarray
        branch -> the boundary's offset at each height [m]; NaN where no particle of the level
        leaves on a kinematic path (the whole level is feeding zone)
    """
    z = np.asarray(z_levels_m, float)
    out = {}
    for name, wall in _branches(geometry).items():
        frac = np.linspace(0.0, 1.0, n_grid)
        s = np.multiply.outer(np.ones_like(z), frac * wall * (1 - 1e-6))
        zz = np.multiply.outer(z, np.ones(n_grid))
        p = predict(geometry, s.ravel(), zz.ravel(), **model)
        core = (~p.caught & np.isfinite(p.residence_s)).reshape(s.shape)
        # outermost core point reached from the axis without a gap
        first_feed = np.where(core.all(axis=1), n_grid, np.argmin(core, axis=1))
        lo = np.where(first_feed > 0, frac[np.maximum(first_feed - 1, 0)], np.nan)
        hi = np.where(first_feed < n_grid, frac[np.minimum(first_feed, n_grid - 1)], 1.0)
        todo = np.isfinite(lo) & (first_feed < n_grid)
        for _ in range(n_bisect):
            if not todo.any():
                break
            mid = (lo + hi) / 2
            p = predict(geometry, mid[todo] * wall * (1 - 1e-6), z[todo], **model)
            c = ~p.caught & np.isfinite(p.residence_s)
            lo_t, hi_t = lo[todo], hi[todo]
            lo_t[c], hi_t[~c] = mid[todo][c], mid[todo][~c]
            lo[todo], hi[todo] = lo_t, hi_t
        edge = np.where(todo, (lo + hi) / 2, np.where(first_feed == n_grid, 1.0, lo))
        out[name] = np.where(first_feed > 0, edge * wall, np.nan)
    return out


def _profile(geometry, z, rate, B_m, B_height_m=math.inf, n=4001):
    out = {}
    for name, wall in _branches(geometry).items():
        s = np.linspace(0.0, wall, n)
        u, w = velocity(geometry, s, np.full(n, z), rate, B_m, B_height_m=B_height_m)
        out[name] = (s, w)
    return out


def fcb_flux_streamline(
    geometry,
    z_levels_m,
    rate: float,
    B_m: float,
    fraction: float = 0.99,
    B_height_m: float = math.inf,
) -> dict[str, np.ndarray]:
    """The streamline(s) enclosing a share of the flow at each height (Tuzun and Nedderman).

    Parameters
    ----------
    geometry : the silo
    z_levels_m : heights [m]
    rate : the geometry's discharge rate [m^3/s; planar m^2/s]
    B_m : kinematic constant [m]
    fraction : the share of the flow inside [-]
    B_height_m : a ``B`` growing with height (:func:`analysis.models.kinematic.velocity`) [m]

    Returns
    -------
    dict of str to numpy.ndarray
        branch -> the boundary's offset from the axis at each height [m]
    """
    out = {name: np.full(len(z_levels_m), np.nan) for name in _branches(geometry)}
    for i, z in enumerate(z_levels_m):
        prof = _profile(geometry, z, rate, B_m, B_height_m)
        # flux beyond the streamline on each branch = (1 - f) / (number of branches) of the total
        total = sum(
            np.trapezoid(ww * geometry.flux_weight(ss), np.abs(ss)) for ss, ww in prof.values()
        )
        for name, (s, w) in prof.items():
            flux = cumulative_trapezoid(w * geometry.flux_weight(s), np.abs(s), initial=0.0)
            target = flux[-1] - (1 - fraction) / len(prof) * total
            out[name][i] = np.interp(target, flux, s) if target > 0 else 0.0
    return out


def fcb_centre_line_fraction(
    geometry,
    z_levels_m,
    rate: float,
    B_m: float,
    fraction: float = 0.01,
    B_height_m: float = math.inf,
) -> dict[str, np.ndarray]:
    """Where the downward speed falls to a share of the outlet axis's at each height (Watson and
    Rotter): the first such offset going out from the axis.

    Parameters
    ----------
    geometry : the silo
    z_levels_m : heights [m]
    rate : the geometry's discharge rate [m^3/s; planar m^2/s]
    B_m : kinematic constant [m]
    fraction : the share of the axis speed [-]
    B_height_m : a ``B`` growing with height (:func:`analysis.models.kinematic.velocity`) [m]

    Returns
    -------
    dict of str to numpy.ndarray
        branch -> the offset at each height [m]; NaN where the speed never falls that far
    """
    out = {name: np.full(len(z_levels_m), np.nan) for name in _branches(geometry)}
    for i, z in enumerate(z_levels_m):
        for name, (s, w) in _profile(geometry, z, rate, B_m, B_height_m).items():
            below = np.nonzero(w < fraction * w[0])[0]
            if len(below):
                k = below[0]
                out[name][i] = np.interp(fraction * w[0], [w[k], w[k - 1]], [s[k], s[k - 1]])
    return out


def semi_infinite_fcb_halfwidth(z_m, B_m, fraction: float = 0.01) -> np.ndarray:
    """Half-width of the 1 %-speed FCB above a point outlet in a semi-infinite bed.

    ``w / w_axis = exp(-s^2 / 4 B z)``, the same Gaussian planar and axisymmetric
    (:func:`analysis.models.kinematic.semi_infinite_velocity`), so
    ``s = sqrt(4 B z ln(1 / fraction))``. The channel grows as ``sqrt(B z)``: at a fixed B/d,
    its width in millimetres grows as the square root of the particle size.

    Parameters
    ----------
    z_m : heights [m]
    B_m : kinematic constant [m]
    fraction : the share of the axis speed [-]

    Returns
    -------
    numpy.ndarray
        [m]
    """
    z = np.asarray(z_m, float)
    return np.sqrt(4 * np.asarray(B_m, float) * z * math.log(1 / fraction))


def B_for_fcb_halfwidth(halfwidth_m, z_m, fraction: float = 0.01) -> np.ndarray:
    """The kinematic constant whose semi-infinite 1 %-speed FCB has a given half-width: the
    inverse of :func:`semi_infinite_fcb_halfwidth`, ``B = s^2 / (4 z ln(1 / fraction))``.
    Table 3.6 at z = 100-500 mm asks for B = 3.5-5.4 mm (issue 11: ``docs/calibration.md``).

    Parameters
    ----------
    halfwidth_m : the half-width(s) [m]
    z_m : their height(s) [m]
    fraction : the share of the axis speed [-]

    Returns
    -------
    numpy.ndarray
        B [m]
    """
    s, z = np.asarray(halfwidth_m, float), np.asarray(z_m, float)
    return s * s / (4 * z * math.log(1 / fraction))
