"""The engineering model of silo emptying (Zhang 1997, 5.2-5.4), planar and axisymmetric, any
outlet position: the kinematic velocity field, a top surface falling as a crater at the angle
of repose, a top flow layer of thickness ``h_t`` and the roll-to-the-axis rule.

The model, as implemented (choices where the thesis is silent are marked (*)):

- **Surface.** The fill starts level at ``H``. After a volume ``V`` has left, the surface is an
  inverted cone (planar: a V) at the repose angle ``beta`` with its apex on the outlet axis,
  ``h_c(V)`` below ``H``, clipped by the walls and by the level ``H``; ``h_c`` solves
  ``geometry.cone_volume(h_c, beta) = V`` ((5.1)-Eq. (5.2) for the cylinder; numerically for any
  geometry, so an eccentric planar outlet gets an asymmetric V).
- **Top flow layer.** A particle is caught when it comes within ``h_t`` (*measured vertically*)
  below the surface's slope line ``H - h_c + tan(beta) |s|``. It then moves instantaneously
  down the slope to the outlet axis, *keeping its depth below the surface* (it arrives
  ``tan(beta) |s|`` lower), and descends vertically along the axis with the axis's kinematic
  speed (5.2.1.2), never above the apex (a particle the apex overtakes rides it down).
- **Kinematic paths** elsewhere, in the field of :mod:`analysis.models.kinematic` scaled by the
  discharge rate.
- **Time-varying rate.** The field scales with ``q(t)`` and nothing else does, so paths are
  integrated against the discharged volume ``V`` (``dx/dV`` = the unit-rate field, a steady
  problem) and ``t`` is recovered from ``V(t) = int q dt`` at the end. This is exact for any
  ``q(t)`` (5.11, 6.4).
- **Exits.** A particle leaves when it reaches the outlet (height ``eps`` = 1e-6 of the fill,
  the rest of the way to z = 0 added in closed form from the local speed). One that has not
  left when the discharge ends (``t_end``) never leaves (NaN), as in the data.

Integration (*): all kinematic paths at once in ``sigma = sqrt(z / z0)`` from 1 to 0, one
adaptive ``scipy.integrate.solve_ivp`` (RK45) on the stacked states with a vectorised field (in
that variable the semi-infinite paths ``s = s0 sqrt(z/z0)`` are straight lines); the moment of
capture by ``scipy.optimize.elementwise.find_root`` on the dense output (every path at once);
the descent along the axis by quadrature of ``1/w`` on the axis
(``scipy.integrate.cumulative_trapezoid`` on a log grid), checked against the apex.
"""

from __future__ import annotations

import collections
import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import cumulative_trapezoid, solve_ivp
from scipy.optimize.elementwise import find_root

from analysis.models.dense_output import StackedDense
from analysis.models.discharge import Discharge
from analysis.models.kinematic import velocity


class Crater:
    """Depth of the surface crater's apex below the fill level against discharged volume,
    ``geometry.cone_volume`` inverted on a fine grid (monotone, so interpolation is exact to
    the grid's second order)."""

    def __init__(self, geometry, repose_deg: float, fill_height_m: float):
        self.tan = math.tan(math.radians(repose_deg))
        reach = max(abs(w) for w in _wall_offsets(geometry))
        h_max = 2 * fill_height_m + reach * self.tan
        self.h = np.concatenate([np.linspace(0.0, 1.0, 3001) ** 2 * h_max])
        self.v = np.asarray(geometry.cone_volume(self.h, repose_deg), float)

    def depth(self, volume) -> np.ndarray:
        """The crater apex's depth below the fill level once a volume has left.

        Parameters
        ----------
        volume : discharged volume(s) [m^3; planar m^2 per unit depth]

        Returns
        -------
        numpy.ndarray
            [m]
        """
        return np.interp(volume, self.v, self.h)

    def depth_rate(self, volume) -> np.ndarray:
        """``d h_c / dV``: the inverse of the crater's cross-section at the fill level.

        Parameters
        ----------
        volume : discharged volume(s) [m^3; planar m^2 per unit depth]

        Returns
        -------
        numpy.ndarray
            [1/m^2; planar 1/m per unit depth]
        """
        dv = np.gradient(self.v, self.h)
        return 1.0 / np.maximum(np.interp(volume, self.v, dv), 1e-300)


def _wall_offsets(geometry) -> tuple[float, float]:
    return geometry.wall_offsets_m


@dataclass
class Prediction:
    """Results of :func:`predict` for n start points.

    Attributes
    ----------
    residence_s : (n,) predicted residence time [s], NaN if the particle never leaves
    caught : (n,) bool, caught by the top flow layer (else it left on a kinematic path)
    caught_at_s : (n,) time of capture [s] (NaN if not caught)
    exit_volume : (n,) discharged volume when it left [m^3; planar m^2]
    paths : list of (k, 3) arrays (s [m], z [m], t [s]) when asked for, else None
    """

    residence_s: np.ndarray
    caught: np.ndarray
    caught_at_s: np.ndarray
    exit_volume: np.ndarray
    paths: list | None = None

    @classmethod
    def of_exits(cls, discharge: Discharge, exit_V, caught, caught_V) -> Prediction:
        """The prediction of exit and capture volumes, mapped to times by the discharge.

        Parameters
        ----------
        discharge : :class:`Discharge` (volume against time)
        exit_V : (n,) discharged volume when each particle left [m^3; planar m^2]; inf: never
        caught : (n,) bool, caught by the top flow layer
        caught_V : (n,) discharged volume at the capture [m^3; planar m^2]; NaN if not caught

        Returns
        -------
        Prediction
        """
        t_exit = discharge.time_of(exit_V)
        return cls(
            residence_s=np.where(np.isfinite(t_exit), t_exit, np.nan),
            caught=caught,
            caught_at_s=np.where(caught, discharge.time_of(np.nan_to_num(caught_V)), np.nan),
            exit_volume=exit_V,
        )


def _unit_field(geometry, s, z, B_m, tol, B_height_m=math.inf):
    return velocity(geometry, s, z, 1.0, B_m, tol, B_height_m)


def _mean_unit_speed(geometry) -> float:
    """Mean downward speed of a unit discharge rate across the silo [m/s per m^3/s]."""
    return 1.0 / geometry.plan_area_m2()


def predict(
    geometry,
    s0_m,
    z0_m,
    *,
    B_m: float,
    top_layer_m: float,
    fill_height_m: float,
    repose_deg: float,
    discharge: Discharge,
    rtol: float = 1e-5,
    tol: float = 1e-6,
    paths: bool = False,
    surface: bool = True,
    B_height_m: float = math.inf,
) -> Prediction:
    """Residence times (and optionally trajectories) of particles by the engineering model.

    Parameters
    ----------
    geometry : any :class:`~analysis.core.geometry.Geometry` (planar, axisymmetric, half cylinder)
    s0_m, z0_m : (n,) the particles' start offsets from the outlet axis and heights [m]
    B_m : kinematic constant [m]
    top_layer_m : thickness of the top flow layer h_t [m] (0: no layer, only the surface)
    fill_height_m : level fill height H [m]
    repose_deg : angle of repose of the top surface [deg]
    discharge : :class:`Discharge` (rate, possibly varying, and end time)
    rtol : relative tolerance of the path integration (scipy.integrate.solve_ivp, RK45)
    tol : accuracy of the velocity series (:mod:`analysis.models.kinematic`)
    paths : also return each trajectory
    surface : False for the steady kinematic model alone (no crater, no top flow layer)
    B_height_m : height scale of a kinematic constant growing with height,
        ``B(z) = B_m (1 + z / B_height_m)`` [m] (default: infinite, constant ``B``;
        :func:`analysis.models.kinematic.velocity`)

    Returns
    -------
    Prediction
        each particle's residence time [s], whether the top layer caught it, and its path
    """
    kw = dict(B_m=B_m, fill_height_m=fill_height_m, repose_deg=repose_deg, discharge=discharge)
    kw |= dict(rtol=rtol, tol=tol, paths=paths, surface=surface, B_height_m=B_height_m)
    return predict_top_layers(geometry, s0_m, z0_m, top_layers_m=[top_layer_m], **kw)[0]


def predict_top_layers(
    geometry,
    s0_m,
    z0_m,
    *,
    B_m: float,
    top_layers_m,
    fill_height_m: float,
    repose_deg: float,
    discharge: Discharge,
    rtol: float = 1e-5,
    tol: float = 1e-6,
    paths: bool = False,
    surface: bool = True,
    B_height_m: float = math.inf,
) -> list[Prediction]:
    """:func:`predict` for several top-layer thicknesses at one field: the kinematic paths do
    not depend on ``h_t``, so they are integrated once, and every layer's captures are found
    in one root search (a fit's profile scan over ``h_t``, issue 14 item 6). Each prediction
    is :func:`predict`'s for its ``h_t``, which calls this with one layer.

    Parameters
    ----------
    geometry, s0_m, z0_m, B_m, fill_height_m, repose_deg, discharge, rtol, tol, paths,
    surface, B_height_m : as :func:`predict`
    top_layers_m : (L,) thicknesses of the top flow layer h_t [m]

    Returns
    -------
    list of Prediction
        one per thickness, in order
    """
    s_all, z_all = np.broadcast_arrays(
        np.atleast_1d(np.asarray(s0_m, float)), np.atleast_1d(np.asarray(z0_m, float))
    )
    if geometry.coordinates == "cylindrical":
        s_all = np.abs(s_all)
    # tracers at one position (rings of a circle, repeated tests) are one path
    pairs, back = np.unique(np.column_stack([s_all, z_all]), axis=0, return_inverse=True)
    if len(pairs) < len(s_all):
        kw = dict(B_m=B_m, top_layers_m=top_layers_m, fill_height_m=fill_height_m)
        kw |= dict(repose_deg=repose_deg, discharge=discharge, rtol=rtol, tol=tol)
        kw |= dict(paths=paths, surface=surface, B_height_m=B_height_m)
        each = predict_top_layers(geometry, pairs[:, 0], pairs[:, 1], **kw)
        return [_expanded(p, back.ravel()) for p in each]
    s0, z0 = s_all.copy(), z_all.copy()
    layers = np.atleast_1d(np.asarray(top_layers_m, float))
    for h in layers:
        _check_model_inputs(z0, fill_height_m, B_m, h)
    n, H, crater = len(s0), fill_height_m, _crater(geometry, repose_deg, fill_height_m)
    tanb, eps = crater.tan, 1e-6 * fill_height_m

    def capture(s, z, V, h):
        if not surface:
            return np.full(np.broadcast_shapes(np.shape(z), np.shape(h)), -1.0)
        return z - (H - crater.depth(V) + tanb * np.abs(s) - h)

    field = functools.partial(_unit_field, geometry, B_m=B_m, tol=tol, B_height_m=B_height_m)
    exit_V_max = discharge.volume_end
    dense, sig_end, grid, Y, y_end = _shared_paths(
        geometry, field, s0, z0, eps, rtol, exit_V_max, (B_m, tol, B_height_m)
    )
    caught, cap_s, cap_z, cap_V = _captures(dense, grid, Y, capture, z0, eps, layers)
    kinematic_V = _exit_volumes(field, y_end, sig_end**2 * z0, eps)
    out = []
    for c, c_s, c_z, c_V in zip(caught, cap_s, cap_z, cap_V, strict=True):
        exit_V = np.where(c, np.nan, kinematic_V)
        if c.any():  # caught particles: roll to the axis, then down it
            axis = _axis_descent(geometry, (B_m, tol, B_height_m), repose_deg, H, eps, exit_V_max)
            exit_V[c] = axis.exit_volumes(c_z[c] - tanb * np.abs(c_s[c]), c_V[c])
        one = Prediction.of_exits(discharge, exit_V, c, c_V)
        if paths:
            one.paths = _assemble_paths(Y.T, grid, z0, c, c_s, c_z, c_V, exit_V, tanb, discharge, n)
        out.append(one)
    return out


@functools.lru_cache(maxsize=8)
def _crater(geometry, repose_deg: float, fill_height_m: float) -> Crater:
    """The :class:`Crater` of a geometry, built once (a fit predicts ~150 times with it)."""
    return Crater(geometry, repose_deg, fill_height_m)


@functools.lru_cache(maxsize=8)
def _axis_descent(geometry, field_key, repose_deg, fill_height_m, eps, V_limit) -> _AxisDescent:
    """The :class:`_AxisDescent` of one field (``field_key`` = B, tol, B's height scale) and
    crater, built once: it does not depend on the top layer, so a fit's h_t steps share it."""
    B_m, tol, B_height_m = field_key
    field = functools.partial(_unit_field, geometry, B_m=B_m, tol=tol, B_height_m=B_height_m)
    crater = _crater(geometry, repose_deg, fill_height_m)
    return _AxisDescent(field, crater, fill_height_m, eps, V_limit)


def _check_model_inputs(z0: np.ndarray, fill_height_m: float, B_m: float, top_m: float) -> None:
    if np.any(z0 <= 0) or np.any(z0 > fill_height_m * (1 + 1e-9)):
        raise ValueError("z0_m: expected start heights inside the fill, 0 < z0 <= fill_height_m")
    if B_m <= 0 or top_m < 0:
        raise ValueError(f"B_m > 0 and top_layer_m >= 0 expected, got {B_m}, {top_m}")


def _exit_volumes(field, y_end: np.ndarray, z_end, eps: float) -> np.ndarray:
    """Discharged volume at each kinematic exit, caught or not: the paths end at height
    ``z_end`` (state ``y_end`` = offsets, then volumes) and go the rest of the way to the
    floor at the local speed."""
    n = len(z_end)
    s_end, V_end = y_end[:n], y_end[n:]
    z_end = np.maximum(z_end, eps)
    _, w_end = field(s_end, z_end)
    return V_end + z_end / np.maximum(w_end, 1e-300)


#: The last few path solves (:func:`_shared_paths`): a fit's scan and its Jacobian ask for the
#: same B with several h_t, and the kinematic paths depend on B alone.
_PATHS: collections.OrderedDict = collections.OrderedDict()
_PATHS_KEPT = 4


def _shared_paths(geometry, field, s0, z0, eps: float, rtol: float, V_end: float, field_key):
    """:func:`_kinematic_paths` and the dense output on its grid, reused when the same paths
    are asked for again (the same geometry, field parameters ``field_key``, start points,
    tolerances and volume scale, compared exactly, so a reuse is bit-identical). The top
    layer, the crater and the discharge's time mapping do not enter the paths: a fit varying
    h_t at one B integrates them once (issue 14 item 6)."""
    key = (geometry, field_key, s0.tobytes(), z0.tobytes(), eps, rtol, V_end)
    hit = _PATHS.get(key)
    if hit is None:
        sol, sig_end = _kinematic_paths(geometry, field, s0, z0, eps, rtol, V_end)
        grid = np.unique(np.concatenate([sol.t, np.linspace(sig_end, 1.0, 801)]))[::-1]
        dense = StackedDense(sol.sol)
        Y = dense(grid)
        Y.flags.writeable = False  # shared between predictions: a use that wrote to it fails
        hit = (dense, sig_end, grid, Y, sol.y[:, -1])
        _PATHS[key] = hit
        while len(_PATHS) > _PATHS_KEPT:
            _PATHS.popitem(last=False)
    else:
        _PATHS.move_to_end(key)
    return hit


def _kinematic_paths(geometry, field, s0, z0, eps: float, rtol: float, V_end: float):
    """Every path to the outlet at once, in ``sigma = sqrt(z / z0)`` from 1 to
    ``sqrt(eps / z0)``: one adaptive RK45 solve of the stacked states (offset, discharged
    volume) with the vectorised unit-rate ``field(s, z) -> (u, w)``; returns the solution
    (dense output) and the final sigma."""
    n = len(z0)
    w_floor = 1e-9 * _mean_unit_speed(geometry)  # slower than this never leaves: cap 1/w

    def rhs(sig, y):
        z = np.maximum(sig * sig * z0, eps)
        u, w = field(y[:n], z)
        w = np.maximum(w, w_floor)
        # [-(u / w) dz, -dz / w] with dz = 2 sig z0, written in place (~10^4 calls a fit):
        # (-2 sig) z0 is -(2 sig z0) to the bit, and (u / w)(-dz) is -(u / w) dz
        minus_dz = (-2 * sig) * z0
        out = np.empty(2 * n)
        np.multiply(np.divide(u, w, out=out[:n]), minus_dz, out=out[:n])
        np.divide(minus_dz, w, out=out[n:])
        return out

    sig_end = math.sqrt(eps / z0.min())
    scale = max(abs(w) for w in _wall_offsets(geometry))
    V_scale = max(V_end, 1e-30)
    sol = solve_ivp(
        rhs,
        (1.0, sig_end),
        np.concatenate([s0, np.zeros(n)]),
        method="RK45",
        rtol=rtol,
        atol=np.concatenate([np.full(n, 1e-9 * scale), np.full(n, 1e-9 * V_scale)]),
        dense_output=True,
    )
    if not sol.success:
        raise RuntimeError(f"engineering model: path integration failed ({sol.message})")
    return sol, sig_end


def _expanded(one: Prediction, back: np.ndarray) -> Prediction:
    """A prediction of the distinct start points handed back to every tracer."""
    return Prediction(
        one.residence_s[back],
        one.caught[back],
        one.caught_at_s[back],
        one.exit_volume[back],
        None if one.paths is None else [one.paths[i] for i in back],
    )


def _captures(dense, grid, Y, capture, z0, eps, layers):
    """Which paths the top flow layer catches, and where, for each layer thickness: the first
    sigma along each path at which ``capture`` turns >= 0 (on the grid, then Chandrupatla's
    bracketing root search, ``scipy.optimize.elementwise.find_root``, on the dense output,
    every caught path of every layer at once); returns ``caught`` and the capture's offset,
    height and discharged volume (NaN if not caught), each (L, n)."""
    n, L = len(z0), len(layers)
    h = np.asarray(layers, float)[:, None, None]
    G = capture(Y[:n], np.maximum(grid[None, :] ** 2 * z0[:, None], eps), Y[n:], h)
    caught = (G >= 0).any(axis=-1)
    cap_s, cap_z, cap_V = (np.full((L, n), np.nan) for _ in range(3))
    lay, idx = np.nonzero(caught)
    if len(idx) == 0:
        return caught, cap_s, cap_z, cap_V
    k = np.argmax(G[lay, idx] >= 0, axis=1)
    sc = np.ones(len(idx))
    # a bracket [grid[k], grid[k - 1]] (grid descends) with G >= 0 at its lower end, < 0 above
    open_ = (k > 0) & (G[lay, idx, k] > 0)
    sc[(k > 0) & ~open_] = grid[k[(k > 0) & ~open_]]
    if open_.any():

        def g(x, i, hi):
            z = np.maximum(x * x * z0[i], eps)
            s, V = _offset_and_volume(dense, x, i, n)
            return capture(s, z, V, hi)

        kk, ii, hh = k[open_], idx[open_], h.ravel()[lay[open_]]
        root = find_root(
            g, (grid[kk], grid[kk - 1]), args=(ii, hh), tolerances=dict(xatol=1e-12, xrtol=4e-16)
        )
        if not np.all(root.success):
            raise RuntimeError("engineering model: a top-layer capture was not bracketed")
        sc[open_] = root.x
    cap_s[lay, idx], cap_V[lay, idx] = _offset_and_volume(dense, sc, idx, n)
    cap_z[lay, idx] = np.maximum(sc * sc * z0[idx], eps)
    return caught, cap_s, cap_z, cap_V


def _offset_and_volume(dense, x, i, n: int):
    """Path ``i``'s offset and discharged volume at ``x`` (the states ``i`` and ``n + i`` of
    the dense output), in one evaluation of both."""
    m = len(i)
    both = dense.at(np.concatenate([x, x]), np.concatenate([i, n + i]))
    return both[:m], both[m:]


class _AxisDescent:
    """Descent along the outlet axis, as discharged volume: ``F(z) = int_eps^z dz / w0`` (w0
    the axis's unit-rate speed) on a log grid, so a free descent from ``z`` takes ``F(z)``;
    the apex ``a(V)`` may overtake a particle, which then rides it down until the axis is
    faster than the apex (the apex slows as the crater widens, the axis speeds up downwards,
    so the particle never meets it again)."""

    def __init__(self, field, crater: Crater, H, eps, V_limit):
        self.z = np.logspace(math.log10(eps), math.log10(2 * H), 1200)
        _, w0 = field(np.zeros_like(self.z), self.z)
        self.w0 = np.maximum(w0, 1e-300)
        self.F = cumulative_trapezoid(1.0 / self.w0, self.z, initial=0.0) + eps / self.w0[0]
        self.crater, self.H, self.eps, self.V_limit = crater, H, eps, V_limit
        self.V = np.linspace(0.0, V_limit, 8001)
        self.apex = H - crater.depth(self.V)
        self.apex_speed = crater.depth_rate(self.V)

    def exit_volumes(self, z_start, V_start) -> np.ndarray:
        """Discharged volume when each particle put on the axis at ``z_start`` (when
        ``V_start`` had left) reaches the outlet; inf if not by the end ((m,) each, every
        particle at once).

        A free descent takes ``F(z_start)``. The apex can overtake the particle only on the
        volume grid's points from ``V_start`` up to that free exit, so those points of every
        particle are checked in one flat array; an overtaken particle rides the apex to the
        first grid point from there on where the axis is faster (:attr:`_next_leave`)."""
        V_start = np.asarray(V_start, float)
        apex0 = self.H - self.crater.depth(V_start)
        z_s = np.minimum(np.asarray(z_start, float), apex0)
        F0 = np.interp(z_s, self.z, self.F)
        V_free = V_start + F0
        out = np.where(V_free <= self.V_limit, V_free, math.inf)
        j = np.searchsorted(self.V, V_start)
        n_pts = np.maximum(np.searchsorted(self.V, V_free, side="left") - j, 0)
        who = np.repeat(np.arange(len(j)), n_pts)  # particle of each (particle, grid point)
        first = np.cumsum(n_pts) - n_pts
        at = j[who] + np.arange(len(who)) - first[who]
        z_free = np.interp(F0[who] - (self.V[at] - V_start[who]), self.F, self.z, left=0.0)
        hit = np.flatnonzero(self.apex[at] <= z_free)
        met, i = np.unique(who[hit], return_index=True)  # each particle's first meeting
        m = self._next_leave[at[hit[i]]]
        rides = m < len(self.V)
        mm = m[rides]
        V_exit = self.V[mm] + np.interp(np.maximum(self.apex[mm], self.eps), self.z, self.F)
        out[met] = math.inf
        out[met[rides]] = np.where(V_exit <= self.V_limit, V_exit, math.inf)
        return np.where(z_s <= self.eps, V_start, out)

    @functools.cached_property
    def _next_leave(self) -> np.ndarray:
        """For each volume grid point, the first from there on where the axis's speed at
        the apex reaches the apex's own (the particle riding it then leaves it); the grid's
        length where there is none."""
        faster = np.interp(np.maximum(self.apex, self.eps), self.z, self.w0) >= self.apex_speed
        idx = np.where(faster, np.arange(len(self.V)), len(self.V))
        return np.minimum.accumulate(idx[::-1])[::-1]


def _assemble_paths(hist, sig, z0, caught, cap_s, cap_z, cap_V, exit_V, tanb, discharge, n):
    out = []
    for i in range(n):
        s = hist[:, i]
        V = hist[:, n + i]
        z = np.maximum(sig**2 * z0[i], 0.0)
        if caught[i]:
            keep = z > cap_z[i]
            s = np.append(s[keep], [cap_s[i], 0.0, 0.0])
            z = np.append(z[keep], [cap_z[i], cap_z[i] - tanb * abs(cap_s[i]), 0.0])
            V = np.append(V[keep], [cap_V[i], cap_V[i], exit_V[i]])
        out.append(np.column_stack([s, z, discharge.time_of(V)]))
    return out
