"""Velocity fields of the kinematic flow model (Mullins 1972; Nedderman and Tuzun 1979; Zhang
1997, 5.2.2), planar and axisymmetric, vectorised over points.

Conventions: ``s`` is the horizontal offset from the outlet axis (planar: signed ``x - a``;
axisymmetric: the radius), ``z`` the height above the floor (the outlet at z = 0). The
functions return ``(u, w)``: ``u`` the horizontal velocity in the +s direction and ``w`` the
*downward* speed, both [m/s]; the velocity vector is ``(u, -w)``.

The model: ``u = B dw/ds`` (material moves towards faster material), and continuity
``du/ds + u/s [axisym.] - dw/dz = 0`` give the diffusion equation ``dw/dz = B lap_s w`` with
``z`` as time, the outlet the source, zero normal velocity at the walls.

Planar, walls at ``x = 0`` and ``W``, outlet of width ``D`` centred at ``a`` (any position)::

    w = Q/W [1 + 2 sum_n cos(k_n x) cos(k_n a) S_n exp(-k_n^2 B z)],  k_n = n pi / W
    u = -2 B Q/W sum_n k_n sin(k_n x) cos(k_n a) S_n exp(-k_n^2 B z)

with ``S_n = sin(k_n D/2)/(k_n D/2)`` (``S_n = 1`` for a point outlet). The same field as a
sum over wall images (Poisson summation) converges fast where the series is slow, near the
outlet::

    w = Q sum_k [G(x - a - 2kW) + G(x + a - 2kW)],
    G(xi) = [erf((xi + D/2)/sqrt(4Bz)) - erf((xi - D/2)/sqrt(4Bz))] / (2D)

(the Gaussian ``exp(-xi^2/4Bz)/sqrt(4 pi B z)`` for a point outlet). Both representations are
exact; the images are used where ``sqrt(2Bz) < W/4``.

Axisymmetric Eq. (5.6), point outlet on the axis of a cylinder of radius R, full-cylinder rate q::

    w = q/(pi R^2) sum_n J0(l_n r) / J0(l_n R)^2 exp(-l_n^2 B z),   J1(l_n R) = 0, l_1 = 0
    u = B dw/dr = -B q/(pi R^2) sum_n l_n J1(l_n r) / J0(l_n R)^2 exp(-l_n^2 B z)

The thesis's Eq. (5.7) drops the factor ``l_n`` that differentiating ``J0(l_n r)`` gives (and has
the opposite sign convention); the form here is the derivative. A half cylinder (the thesis's
model silo) carries half the full cylinder's flux: its field is the full one for ``q / 0.5``.

Semi-infinite beds (no walls)::

    planar:  w = Q / sqrt(4 pi B z) exp(-s^2 / 4Bz),   u = -s/(2z) w
    axisym:  w = q / (4 pi B z) exp(-r^2 / 4Bz),       u = -r/(2z) w

Accuracy: the number of series terms is chosen per call so that the omitted tail is below
``tol`` times the mean speed ``Q/W`` (``q/(pi R^2)``) in both components. Near an axisymmetric
outlet, where the series would need more than ``N_MAX`` terms, the semi-infinite solution is
used; its error there (the missing wall reflection) is below ``2 X exp(-X)`` of the mean
speed, ``X = (R - r)^2/(4Bz)``, and it is used only where that bound is below ``tol``
(``X >= 17.4`` for ``tol = 1e-6``). Low down beside the wall, where both the wall and the
axis are that far in the same measure, the field is below ``tol`` of the mean speed and is
taken as the outlet's Gaussian tail plus its reflection in the wall.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq
from scipy.special import erf, j0, j1, jn_zeros

from analysis.core.geometry import AxisymmetricGeometry, PlanarGeometry

#: largest number of series terms used in one evaluation
N_MAX = 4000
_ZEROS = np.concatenate([[0.0], jn_zeros(1, N_MAX - 1)])  # l_n R: J1 = 0, l_1 = 0
_INV_J0SQ = 1.0 / j0(_ZEROS) ** 2


# the ufuncs' reductions called directly: ndarray.max / .min / .any are these behind a Python
# wrapper, and a path solve reduces ~3 arrays in each of ~10^4 field evaluations
_max, _min, _any = np.maximum.reduce, np.minimum.reduce, np.logical_or.reduce


def _arrays(s, z):
    s, z = np.asarray(s, float), np.asarray(z, float)
    if s.shape != z.shape:  # a path solve calls this ~10^4 times with equal shapes
        s, z = np.broadcast_arrays(s, z)
    if _any(z <= 0):
        raise ValueError(
            "z_m: expected heights > 0 above the outlet (the field is singular at z = 0)"
        )
    return s, z


@lru_cache(maxsize=32)
def _x_tol(tol: float) -> float:
    """X = (R - r)^2 / 4Bz beyond which the semi-infinite solution's error bound 2 X e^-X
    (of the mean speed) is below ``tol``: the root above X = 1."""
    return float(brentq(lambda X: math.log(2 * X) - X - math.log(tol), 1.0, 800.0))


def _n_terms(amplitude, tol: float) -> int:
    """Smallest N with sum_{n >= N} amplitude[n] < tol (amplitudes decreasing far out)."""
    tail = np.cumsum(amplitude[::-1])[::-1]
    ok = np.nonzero(tail < tol)[0]
    if len(ok) == 0:
        raise ValueError(f"kinematic series: {len(amplitude)} terms do not reach tol = {tol:g}")
    return max(int(ok[0]), 1)


def series_terms(geometry, z_m: float, B_m: float, tol: float = 1e-6) -> int:
    """The number of series terms the field uses at a height.

    Parameters
    ----------
    geometry : the silo
    z_m : the height [m]
    B_m : kinematic constant [m]
    tol : accuracy of the mean speed [-]

    Returns
    -------
    int
        0 where the images (planar) or the semi-infinite solution (axisymmetric) are used
    """
    if geometry.coordinates == "cartesian":
        W = geometry.width_m
        if math.sqrt(2 * B_m * z_m) < W / 4:
            return 0
        k = np.arange(N_MAX) * math.pi / W
        amp = 2 * np.exp(-(k**2) * B_m * z_m) * np.maximum(1.0, B_m * k)
        return _n_terms(amp, tol)
    R = geometry.radius_m
    if R**2 / (4 * B_m * z_m) >= _x_tol(tol):
        return 0
    return _axi_terms(R, B_m, z_m, tol)


def _axi_terms(R, B, z, tol):
    lam = _ZEROS / R
    # only terms that can matter: exp(-l^2 B z) below 1e-30 beyond
    cut = min(N_MAX, int(np.searchsorted(lam**2 * B * z, 70.0)) + 2)
    amp = _INV_J0SQ[:cut] * np.exp(-(lam[:cut] ** 2) * B * z) * np.maximum(1.0, B * lam[:cut])
    return _n_terms(amp, tol)


# ---------------------------------------------------------------- planar


def _planar_series(x, z, Q, B, W, a, D, n):
    k = np.arange(1, n) * math.pi / W
    S = (
        np.sinc(k * D / (2 * math.pi)) if D > 0 else np.ones_like(k)
    )  # np.sinc(t) = sin(pi t)/(pi t)
    coef = np.cos(k * a) * S
    e = np.exp(-np.multiply.outer(B * z, k**2))  # (..., n-1)
    kx = np.multiply.outer(x, k)
    w = Q / W * (1 + 2 * np.sum(np.cos(kx) * coef * e, axis=-1))
    u = -2 * B * Q / W * np.sum(np.sin(kx) * (k * coef) * e, axis=-1)
    return u, w


@lru_cache(maxsize=64)
def _image_centres(K: int, a: float, W: float) -> tuple[float, ...]:
    """The outlet's images in the walls at ``x = 0`` and ``W``: ``+-a + 2 k W`` for ``k`` in
    ``-K .. K + 1``, interleaved, as Python floats (built once per ``K``: a path solve asks
    ~10^4 times, and choosing the few in reach of a ~70-point state is quicker on a tuple
    than with array masks)."""
    k2W = 2 * np.arange(-K, K + 2) * W
    return tuple(np.column_stack([a + k2W, -a + k2W]).ravel().tolist())


@lru_cache(maxsize=64)
def _outlet_edges(D: float) -> np.ndarray:
    """``+D/2`` and ``-D/2`` as a column, to add to an (n,) array: both outlet edges in one
    ufunc call (``xi + (-D/2)`` is ``xi - D/2`` to the bit)."""
    e = np.array([[D / 2], [-D / 2]])
    e.flags.writeable = False
    return e


def _planar_images(x, z, Q, B, W, a, D, z_max: float | None = None):
    # a path solve calls this ~10^4 times on ~70 points, where each numpy call's dispatch
    # costs more than its arithmetic: few calls, array methods, the images in reach chosen
    # in Python, one image (the usual case low in the silo) without the broadcast and sum;
    # the same numbers to the bit (issue 14 item 6)
    sig = np.sqrt(4 * B * z)
    # sqrt and a product by B > 0 are monotonic: max(sig) = sqrt(4 B max z), to the bit
    sig_max = math.sqrt(4 * B * (float(_max(z)) if z_max is None else z_max))
    K = math.ceil(5 * sig_max / (2 * W)) + 1  # 5 max(sig) is max(5 sig), to the bit
    # images more than 7 sigma (plus half the outlet) from every point add < 1e-21 of the
    # main term: dropped, and the rest summed in one broadcast
    reach = 7 * sig_max + D / 2
    x_lo, x_hi = float(_min(x)) - reach, float(_max(x)) + reach
    c = [v for v in _image_centres(K, a, W) if x_lo <= v <= x_hi]
    if D > 0 and len(c) == 1:
        edges = (x - c[0] + _outlet_edges(D)) / sig  # (2, n): (xi + D/2) / sig, (xi - D/2) / sig
        e, g = erf(edges), np.exp(-(edges * edges))
        return Q * B * ((g[0] - g[1]) / (D * _SQRT_PI * sig)), Q * ((e[0] - e[1]) / (2 * D))
    xi = x[..., None] - np.array(c)
    sg = sig[..., None]
    if D > 0:
        hi, lo = (xi + D / 2) / sg, (xi - D / 2) / sg
        w = (erf(hi) - erf(lo)).sum(axis=-1) / (2 * D)
        dw = (np.exp(-(hi**2)) - np.exp(-(lo**2))).sum(axis=-1) / (D * _SQRT_PI * sig)
    else:
        g = np.exp(-((xi / sg) ** 2)) / (_SQRT_PI * sg)
        w = g.sum(axis=-1)
        dw = (-2 * xi / sg**2 * g).sum(axis=-1)
    return Q * B * dw, Q * w


_SQRT_PI = math.sqrt(math.pi)  # np.sqrt(np.pi), to the bit (both correctly rounded)


def planar_velocity(
    geometry: PlanarGeometry, s_m, z_m, rate_m2_s: float, B_m: float, tol: float = 1e-6
):
    """The planar kinematic field, finite outlet of ``geometry.outlet_width_m``.

    Parameters
    ----------
    geometry : a :class:`~analysis.core.geometry.PlanarGeometry`
    s_m, z_m : offsets from the outlet axis and heights [m] (arrays broadcast)
    rate_m2_s : the volume rate per unit depth [m^2/s] (a rate for the geometry's depth is
        divided by it)
    B_m : kinematic constant [m]
    tol : accuracy of the series [-]

    Returns
    -------
    u, w : numpy.ndarray
        the horizontal (away from the axis) and downward velocity components [m/s]
    """
    s, z = _arrays(s_m, z_m)
    W, a, D = geometry.width_m, geometry.outlet_centre_m, geometry.outlet_width_m
    Q = rate_m2_s / geometry.depth_m
    x = s + a
    if s.size:
        # low in the silo, every point: the images alone, unmasked (max sqrt(2 B z) is
        # sqrt(2 B max z) to the bit, one reduction instead of a mask of every point)
        z_max = float(_max(z))
        if s.ndim and math.sqrt(2 * B_m * z_max) < W / 4:
            return _planar_images(x, z, Q, B_m, W, a, D, z_max)
    near = np.sqrt(2 * B_m * z) < W / 4
    u, w = np.empty_like(s), np.empty_like(s)
    if near.any():
        u[near], w[near] = _planar_images(x[near], z[near], Q, B_m, W, a, D)
    if (~near).any():
        n = series_terms(geometry, float(z[~near].min()), B_m, tol)
        u[~near], w[~near] = _planar_series(x[~near], z[~near], Q, B_m, W, a, D, n)
    return u, w


# ---------------------------------------------------------------- axisymmetric


def _axi_series(r, z, q, B, R, n):
    lam = _ZEROS[:n] / R
    c = _INV_J0SQ[:n]
    e = np.exp(-np.multiply.outer(B * z, lam**2)) * c
    lr = np.multiply.outer(r, lam)
    w = q / (math.pi * R**2) * np.sum(j0(lr) * e, axis=-1)
    u = -B * q / (math.pi * R**2) * np.sum(lam * j1(lr) * e, axis=-1)
    return u, w


def axisymmetric_velocity(
    geometry: AxisymmetricGeometry, r_m, z_m, rate_m3_s: float, B_m: float, tol: float = 1e-6
):
    """The axisymmetric kinematic field, Eq. (5.6).

    Parameters
    ----------
    geometry : an :class:`~analysis.core.geometry.AxisymmetricGeometry` (or half cylinder)
    r_m, z_m : radii and heights [m] (arrays broadcast)
    rate_m3_s : the geometry's rate [m^3/s] (a half cylinder's is half the full one)
    B_m : kinematic constant [m]
    tol : accuracy of the series [-]

    Returns
    -------
    u, w : numpy.ndarray
        the horizontal (away from the axis) and downward velocity components [m/s]
    """
    r, z = _arrays(np.abs(np.asarray(r_m, float)), z_m)
    R = geometry.radius_m
    q = rate_m3_s / geometry.fraction
    u, w = np.empty_like(r), np.empty_like(r)
    X_wall = np.maximum(R - r, 0.0) ** 2 / (4 * B_m * z)
    X_axis = r**2 / (4 * B_m * z)
    near = X_wall >= _x_tol(tol)  # the wall is too far to matter
    faint = ~near & (X_axis >= _x_tol(tol))  # low down by the wall: the field is ~0
    if near.any():
        u[near], w[near] = semi_infinite_velocity("axisymmetric", r[near], z[near], q, B_m)
    if faint.any():
        # the outlet's Gaussian tail and its reflection in the wall, both below tol
        u1, w1 = semi_infinite_velocity("axisymmetric", r[faint], z[faint], q, B_m)
        u2, w2 = semi_infinite_velocity("axisymmetric", 2 * R - r[faint], z[faint], q, B_m)
        u[faint], w[faint] = u1 - u2, w1 + w2
    rest = ~near & ~faint
    if rest.any():
        n = _axi_terms(R, B_m, float(z[rest].min()), tol)
        u[rest], w[rest] = _axi_series(r[rest], z[rest], q, B_m, R, n)
    return u, w


def semi_infinite_velocity(kind: str, s_m, z_m, rate: float, B_m: float):
    """The kinematic field in a semi-infinite bed above a point outlet.

    Parameters
    ----------
    kind : ``"planar"`` or ``"axisymmetric"``
    s_m, z_m : offsets (radii) from the outlet axis and heights [m] (arrays broadcast)
    rate : the rate: planar [m^2/s], axisymmetric the full-space rate [m^3/s]
    B_m : kinematic constant [m]

    Returns
    -------
    u, w : numpy.ndarray
        the horizontal (away from the axis) and downward velocity components [m/s]
    """
    s, z = _arrays(s_m, z_m)
    g = np.exp(-(s**2) / (4 * B_m * z))
    if kind == "planar":
        w = rate / np.sqrt(4 * math.pi * B_m * z) * g
    elif kind == "axisymmetric":
        w = rate / (4 * math.pi * B_m * z) * g
    else:
        raise ValueError(f"kind: expected planar or axisymmetric, got {kind!r}")
    return -s / (2 * z) * w, w


def velocity(
    geometry, s_m, z_m, rate: float, B_m: float, tol: float = 1e-6, B_height_m: float = math.inf
):
    """The kinematic field of a geometry (planar, axisymmetric or half cylinder).

    ``B_height_m`` (default: infinite, a constant ``B``): the kinematic constant grows with
    height, ``B(z) = B_m (1 + z / B_height_m)``, as the diffusion length Choi, Kudrolli and
    Bazant (2005) measured does. With ``dw/dz = B(z) lap_s w`` the height enters only through
    ``zeta = int_0^z B dz = B_m z_eq``, ``z_eq = z + z^2 / (2 B_height_m)``, so the field is
    the constant-``B_m`` one at the equivalent height ``z_eq``, its ``u = B(z) dw/ds`` scaled
    by ``B(z) / B_m``: exact, for every geometry and representation above.

    Parameters
    ----------
    geometry : the silo
    s_m, z_m : offsets from the outlet axis and heights [m] (arrays broadcast)
    rate : the geometry's volumetric rate [m^3/s; planar m^2/s per depth]
    B_m : kinematic constant at the outlet [m]
    tol : accuracy of the series [-]
    B_height_m : the height over which B doubles [m]

    Returns
    -------
    u, w : numpy.ndarray
        the horizontal (away from the axis) and downward velocity components [m/s]
    """
    if B_m <= 0:
        raise ValueError(f"B_m: expected a kinematic constant > 0, got {B_m}")
    if not B_height_m > 0:
        raise ValueError(f"B_height_m: expected a height scale > 0 [m], got {B_height_m}")
    if math.isfinite(B_height_m):
        z = np.asarray(z_m, float)
        u, w = velocity(geometry, s_m, z + z * z / (2 * B_height_m), rate, B_m, tol)
        return u * (1 + z / B_height_m), w
    # the one switch on the geometry: the planar and the cylindrical kinematic solutions
    if geometry.coordinates == "cartesian":
        return planar_velocity(geometry, s_m, z_m, rate, B_m, tol)
    if geometry.coordinates == "cylindrical":
        return axisymmetric_velocity(geometry, s_m, z_m, rate, B_m, tol)
    raise TypeError(f"geometry: expected cartesian or cylindrical coordinates, got {geometry!r}")


def centre_line_speed_semi_infinite(kind: str, z_m, rate: float, B_m: float):
    """Downward speed on the outlet axis of a semi-infinite bed: planar ``Q / sqrt(4 pi B z)``,
    axisymmetric ``q / (4 pi B z)``.

    Parameters
    ----------
    kind : ``"planar"`` or ``"axisymmetric"``
    z_m : heights [m]
    rate : planar [m^2/s], axisymmetric the full-space rate [m^3/s]
    B_m : kinematic constant [m]

    Returns
    -------
    numpy.ndarray
        [m/s]
    """
    return semi_infinite_velocity(kind, 0.0, z_m, rate, B_m)[1]
