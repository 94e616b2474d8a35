"""The thesis's inverse analysis: one particle path at a time (Zhang 1997, 7.3-7.4, ch. 8), in a
dimensionally consistent form.

**The path.** Nodes ``(r_k, z_k)``, ``k = 0..n``: the start ``(r_0, z_0)``, the path's radii
``r_1 .. r_{n-1}`` at the marker levels below, and the outlet ``(0, 0)``. Between nodes the path
is straight, ``dr/dz = m_i`` on segment ``i`` (node ``i-1`` to node ``i``).

**Speed on a segment.** The thesis assumes the flow near a segment is parallel to it,
``v_r = m_i v_z`` Eq. (7.3). With the downward speed ``w = -v_z``, continuity Eq. (7.4) becomes
``m_i (dw/dr + w/r) + dw/dz = 0``, whose characteristics are the lines ``dr/dz = m_i``, along
which ``d(r w) = 0``. So on segment ``i``

.. math::  w = c_i / r \\quad\\text{(axisymmetric)}, \\qquad w = c_i \\quad\\text{(planar)}

with one constant per segment. The thesis's Eqs. (7.5)-(7.8) write this constant inside an
exponential of lengths, ``exp(r - ln r - tan(theta) z)``, which has no value in any unit; the
form above is what continuity gives. The segment's time is then closed-form:

.. math::  \\Delta t_i = \\int dz / w = \\frac{(z_{i-1} - z_i)(r_{i-1} + r_i)}{2 c_i}
           \\quad\\text{(axisym.)}, \\qquad \\frac{z_{i-1} - z_i}{c_i} \\quad\\text{(planar)}

**Nodes.** The speed's magnitude ``w sqrt(1 + m^2)`` is continuous at each node (7.12 in
consistent form): ``c_{i+1} = c_i sqrt((1 + m_i^2) / (1 + m_{i+1}^2))``. With the start speed
``v_z0`` (``c_1 = v_z0 r_0``, planar ``c_1 = v_z0``) every ``c_i`` follows.

**Fit Eq. (7.13).** ``x = [v_z0, r_1 .. r_{n-1}]`` minimises
``F = sum_{j=1}^{n} (dt_{0,j} - dt'_{0,j})^2``, the computed against the "measured" moving times
from the start to each node: ``dt'_{0,j} = (T_0 - T_s) - T_j`` (7.11, 7.15), ``T`` from the
residence-time field, ``T_s`` the time the starting particle stood still (the nodes below lie in
the early channel: their particles moved from the start; ``T_n = 0`` at the outlet). With a
varying rate Eq. (7.21) the times are measured in discharged volume over the initial rate,
``(V(T) - V(T_s)) / q_0``. Solved with ``scipy.optimize.least_squares`` (bounds keep radii
inside the silo, speeds positive).

**Planar data.** On a straight segment the planar speed is constant: such a path cannot
converge and speed up towards the outlet, which real planar flow does. The single-path form is
kept for planar data only to show that failure (see the tests); use the stream tubes
(:mod:`analysis.inverse.stream_tubes`).

**Time-dependent FCB Eqs. (7.16)-(7.17).** The FCB at time ``T'`` is the outermost core path: add
``r_0`` (at the level where FCB and top layer meet) to the unknowns and require
``Q_exit = Q_cone + psi Q_flow``. ``Q_flow`` is the volume inside the FCB: the path's surface of
revolution up to ``z_0``, then a straight line from ``(r_0, z_0)`` to the crater's rim (the top
flow layer's lower edge, *assumed* straight), up to the initial surface, less the crater
``Q_cone``. Two solutions: the thesis's trial scan (least squares per trial ``r_0``, the trial
with the smallest ``|dQ|/Q_exit`` kept, 8.5) and one constrained solve (SLSQP, ``dQ = 0``).

**Fully developed FCB Eqs. (7.18)-(7.20).** The velocity profile at a level from paths started at
several radii (``v_z0`` of each), the influx ``q = int_0^{r_FCB} pi r v_z dr`` (half cylinder;
``2 pi r`` full), ``q_1 = (1 - psi) q`` against ``q_exit``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import trapezoid
from scipy.optimize import OptimizeResult, least_squares, minimize

from analysis.core.batched import BatchedSteps
from analysis.inverse.residence_field import ResidenceField
from analysis.models.discharge import Discharge
from analysis.models.engineering_model import Crater


class InverseError(RuntimeError):
    """An inverse fit failed (did not converge, or the data cannot define the path)."""


def segment_times(geometry, v_z0: float, r: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Times on the segments of a path.

    Parameters
    ----------
    geometry : the silo
    v_z0 : the downward speed at the first node [m/s] (or (P,), a batch of paths)
    r, z : the nodes' offsets (n,) (or (P, n)) and heights (n,) [m], ``z`` descending, the
        last node the outlet

    Returns
    -------
    numpy.ndarray
        (n - 1,) (or (P, n - 1)) [s]
    """
    r, z = np.asarray(r, float), np.asarray(z, float)
    dz = z[:-1] - z[1:]
    m = (r[..., :-1] - r[..., 1:]) / dz
    grow = np.sqrt((1 + m[..., :-1] ** 2) / (1 + m[..., 1:] ** 2))
    # continuity along the tube: v x (tube weight) x width is constant (Eq. (7.13))
    wt = geometry.tube_weight(r)
    first = np.ones(r.shape[:-1] + (1,))
    c = np.asarray(v_z0, float)[..., None] * wt[..., :1]
    c = c * np.concatenate([first, np.cumprod(grow, axis=-1)], axis=-1)
    with np.errstate(divide="ignore"):
        return dz * (wt[..., :-1] + wt[..., 1:]) / (2 * c)


def node_speeds(geometry, v_z0: float, r, z) -> np.ndarray:
    """The downward speed at the start of each segment of a path.

    Parameters
    ----------
    geometry : the silo
    v_z0 : the downward speed at the first node [m/s]
    r, z : the nodes' offsets and heights [m], ``z`` descending

    Returns
    -------
    numpy.ndarray
        (n - 1,) [m/s]
    """
    r, z = np.asarray(r, float), np.asarray(z, float)
    m = (r[:-1] - r[1:]) / (z[:-1] - z[1:])
    grow = np.sqrt((1 + m[:-1] ** 2) / (1 + m[1:] ** 2))
    c = np.concatenate([[1.0], np.cumprod(grow)])
    wt = geometry.tube_weight(r)
    return v_z0 * wt[0] * c / np.maximum(wt[:-1], 1e-12)


@dataclass
class PathFit:
    """One fitted path: ``r_m``, ``z_m`` (nodes, outlet last), ``v_z0`` [m/s], ``F`` [s^2]
    Eq. (7.13), ``measured_s`` and ``computed_s`` (moving times from the start to each node),
    ``result`` (the scipy result)."""

    r_m: np.ndarray
    z_m: np.ndarray
    v_z0: float
    F: float
    measured_s: np.ndarray
    computed_s: np.ndarray
    result: OptimizeResult


def _measured(
    field: ResidenceField, r, z, T_s: float, discharge: Discharge | None, to_outlet: bool = True
):
    """Moving times from node 0 to each node j >= 1 (7.11, 7.15; Eq. (7.21) with a rate). With
    ``to_outlet`` the last node is the outlet (time 0); else it is a marker level. ``r`` may
    carry a leading batch axis."""
    if to_outlet:
        T = field.at_levels_z(r[..., :-1], z[:-1])
        T = np.concatenate([T, np.zeros(T.shape[:-1] + (1,))], axis=-1)
    else:
        T = field.at_levels_z(r, z)
    if discharge is None:
        return (T[..., :1] - T_s) - T[..., 1:]
    V = discharge.volume_at(T)
    return (V[..., :1] - float(discharge.volume_at(T_s)) - V[..., 1:]) / _reference_rate(discharge)


@functools.lru_cache(maxsize=16)
def _reference_rate(discharge: Discharge) -> float:
    """The rate that turns volumes into the equivalent times of Eq. (7.21): the rate at
    opening, or for a record that starts at rest (an outlet opening) the mean rate (any
    reference rate scales the equivalent times alike). Once per discharge: a path fit asks
    ~10^3 times, and a fitted record's rate is a polynomial evaluation."""
    q0 = float(discharge.rate_at(0.0))
    return q0 if q0 > 0 else discharge.volume_end / discharge.t_end_s


#: The other starts of :func:`fit_path`'s multi-start: the first start (speed and radii) scaled.
START_FACTORS = (0.3, 3.0)
#: A path fit whose F is below this share of F at its start fits the times exactly: no other
#: start can do better, so none is tried.
EXACT_FIT = 1e-12


def _radius_bound(geometry) -> float:
    return geometry.outer_wall_m


def path_times(
    geometry,
    field: ResidenceField,
    v_z0: float,
    r,
    z,
    T_s: float,
    discharge: Discharge | None,
    to_outlet: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """The computed and measured moving times of a path (see :func:`fit_path`).

    Parameters
    ----------
    geometry : the silo
    field : the residence-time field
    v_z0 : the downward speed at the first node [m/s] (or (P,), a batch of paths)
    r, z : the nodes' offsets (n,) (or (P, n)) and heights (n,) [m], ``z`` descending
    T_s : the time the marker stood still before moving, Eq. (7.15) [s]
    discharge : a varying rate (Eq. (7.21)); None: constant
    to_outlet : times from node 0 to each node; else from each node to the last one

    Returns
    -------
    computed, measured : numpy.ndarray
        [s]
    """
    dt = segment_times(geometry, v_z0, r, z)
    meas = _measured(field, r, z, T_s, discharge, to_outlet)  # node 0 -> node j
    if to_outlet:
        return np.cumsum(dt, axis=-1), meas
    first = np.zeros(meas.shape[:-1] + (1,))
    to_last = meas[..., -1:] - np.concatenate([first, meas[..., :-1]], axis=-1)
    return np.cumsum(dt[..., ::-1], axis=-1)[..., ::-1], to_last


def fit_path(
    geometry,
    field: ResidenceField,
    r0_m: float,
    z_nodes_m,
    *,
    T_s: float = 0.0,
    x0=None,
    discharge: Discharge | None = None,
    to_outlet: bool = True,
    multi_start: bool = True,
) -> PathFit:
    """Fit the path started at ``(r0_m, z_nodes_m[0])`` through the levels ``z_nodes_m``
    (descending) to the residence-time field Eq. (7.13).

    ``to_outlet=True`` (default) ends the path at the outlet ``(0, 0)``, so the totals are the
    full residence times and the problem is determined (n residuals, n unknowns).
    ``to_outlet=False`` is the thesis's own form Eq. (8.7): the path ends at the lowest marker
    level with its radius there free, and the residuals are the times from each node to that
    last node. That leaves one unknown more than residuals: least squares returns the solution
    nearest its start, as the thesis's GRG did, so the result depends on the starting point.

    Parameters
    ----------
    geometry : the silo
    field : the residence-time field
    r0_m : the start's offset [m]
    z_nodes_m : the levels, descending [m]
    T_s : the time the marker stood still, Eq. (7.15) [s]
    x0 : the start ``[v_z0 [m/s], r_1 .. r_n [m]]`` (default: 20 mm/s Eq. (8.10) and the
        semi-infinite path ``r = r_0 sqrt(z / z_0)`` Eq. (8.9)); unless that start fits the
        times exactly, the start scaled by each of :data:`START_FACTORS` is tried too and the
        lowest F kept (F has several minima)
    discharge : a varying rate (Eq. (7.21)); None: constant
    to_outlet : end at the outlet (above)
    multi_start : False: the one start, for a continuation from a neighbouring path's solution

    Returns
    -------
    PathFit

    Raises
    ------
    InverseError
        when no start converges
    """
    p = _PathProblem(geometry, field, r0_m, z_nodes_m, T_s, discharge, to_outlet)
    if x0 is None:
        x0 = np.concatenate([[0.020], r0_m * np.sqrt(p.z[1 : 1 + p.n_free] / p.z[0])])
    x0 = np.asarray(x0, float)
    res = p.solve(x0)
    # multi-start (issue 14 item 1): F has other minima (Table 8.1 from r0 = 50 mm: F = 0.41 s^2
    # from the documented start, 0.14 from 0.3 x it), so unless the first solve fits the times
    # exactly, the start scaled by each of START_FACTORS is tried too and the lowest F kept
    scale_t = float(np.sum(p.resid(np.clip(x0, p.lo, p.hi)) ** 2)) or 1.0
    for f in START_FACTORS if multi_start and 2 * res.cost > EXACT_FIT * scale_t else ():
        other = p.solve(x0 * f)
        if other.success and (not res.success or other.cost < res.cost):
            res = other
    if not res.success:
        raise InverseError(f"path fit from r0 = {r0_m:.4f} m did not converge: {res.message}")
    c, m = p.times(res.x)
    return PathFit(p.nodes(res.x), p.z, float(res.x[0]), float(2 * res.cost), m, c, res)


class _PathProblem:
    """The least-squares problem of :func:`fit_path`: the unknowns ``x = [v_z0, r_1 ..]``
    (the nodes' radii below the start, the outlet's fixed at 0 when ``to_outlet``), their
    bounds, the residuals of Eq. (7.13) and one bounded solve."""

    def __init__(self, geometry, field, r0_m, z_nodes_m, T_s, discharge, to_outlet):
        z = np.asarray(z_nodes_m, float)
        self.z = np.concatenate([z, [0.0]]) if to_outlet else z
        self.n_free = len(self.z) - 2 if to_outlet else len(self.z) - 1
        self.geometry, self.field, self.r0_m = geometry, field, r0_m
        self.T_s, self.discharge, self.to_outlet = T_s, discharge, to_outlet
        R = _radius_bound(geometry)
        lo_r = -R if geometry.coordinates == "cartesian" else 1e-6  # a radius stays off the axis
        self.lo = np.concatenate([[1e-6], np.full(self.n_free, lo_r)])
        self.hi = np.concatenate([[10.0], np.full(self.n_free, R)])

    def nodes(self, x):
        """(..., n) unknowns -> (..., nodes) the nodes' offsets (leading axes: a batch)."""
        ends = [np.full(x.shape[:-1] + (1,), self.r0_m), x[..., 1:]]
        ends += [np.zeros(x.shape[:-1] + (1,))] if self.to_outlet else []
        return np.concatenate(ends, axis=-1)

    def times(self, x):
        """The computed and measured moving times of the path ``x`` (:func:`path_times`)."""
        geometry, field, z = self.geometry, self.field, self.z
        return path_times(
            geometry, field, x[..., 0], self.nodes(x), z, self.T_s, self.discharge, self.to_outlet
        )

    def resid(self, x):
        """(n,) or a batch (P, n) of unknowns -> the residuals of Eq. (7.13)."""
        c, m = self.times(x)
        return c - m

    def solve(self, x_start):
        return least_squares(
            self.resid,
            np.clip(x_start, self.lo, self.hi),
            bounds=(self.lo, self.hi),
            x_scale="jac",
            xtol=1e-9,
            ftol=1e-10,
            gtol=1e-10,
            max_nfev=3000,
            workers=BatchedSteps(self.resid),  # the Jacobian's columns in one call of resid
        )


# ---------------------------------------------------------------- the FCB at a time T'


def flow_volume(geometry, r, z, H: float, crater_depth: float, repose_deg: float) -> float:
    """The volume inside the FCB path, closed above ``z_0`` by a straight line to the crater's
    rim, up to the initial surface (axisymmetric geometries; see the module docstring). The
    crater itself is included.

    Parameters
    ----------
    geometry : an axisymmetric geometry
    r, z : the path's nodes [m], ``z`` descending to the outlet
    H : the initial surface's height [m]
    crater_depth : the crater apex's depth below it [m]
    repose_deg : the crater's angle [deg]

    Returns
    -------
    float
        [m^3]
    """
    t = math.tan(math.radians(repose_deg))
    R = geometry.radius_m
    r_rim = min(crater_depth / t, R)
    z_rim = H - crater_depth + t * r_rim
    rr = np.concatenate([[r_rim], r])
    zz = np.concatenate([[max(z_rim, z[0])], z])
    a, b, dz = rr[:-1], rr[1:], zz[:-1] - zz[1:]
    vol = float(np.sum(math.pi * dz * (a * a + a * b + b * b) / 3))
    vol += math.pi * r_rim**2 * max(H - zz[0], 0.0)
    return vol * geometry.fraction


@dataclass
class FCBAtTime:
    """The time-dependent FCB: ``trials`` (r0 [m], PathFit, dQ/Q_exit) of the scan, ``chosen``
    (the trial with the smallest ``|dQ|``), ``constrained`` (PathFit of the SLSQP solve, with its
    ``r_m[0]``) and ``constrained_dq``."""

    trials: list
    chosen: tuple
    constrained: PathFit | None
    constrained_dq: float


def fcb_at_time(
    geometry,
    field: ResidenceField,
    z_nodes_m,
    r0_trials_m,
    *,
    q_exit_m3: float,
    q_cone_m3: float,
    dilation: float,
    fill_height_m: float,
    repose_deg: float,
    discharge: Discharge | None = None,
    constrained: bool = True,
    to_outlet: bool = True,
) -> FCBAtTime:
    """Eqs. (7.16)-(7.17) at one time: the trial scan over ``r0_trials_m`` and one constrained
    solve.

    Parameters
    ----------
    geometry : an axisymmetric geometry
    field : the residence-time field
    z_nodes_m : the path's levels, descending [m]
    r0_trials_m : the start offsets tried [m]
    q_exit_m3 : the volume discharged by then [m^3]
    q_cone_m3 : the crater's (measured) volume [m^3]
    dilation : psi [-]
    fill_height_m : the initial surface's height [m]
    repose_deg : the crater's angle [deg]
    discharge : a varying rate (Eq. (7.21)); None: constant
    constrained : solve for the start that balances the volumes (else the scan alone)
    to_outlet : the paths end at the outlet (:func:`fit_path`)

    Returns
    -------
    FCBAtTime
    """
    crater = Crater(geometry, repose_deg, fill_height_m)
    h_c = float(crater.depth(q_cone_m3))

    def dq(r, z):
        q_flow = flow_volume(geometry, r, z, fill_height_m, h_c, repose_deg) - q_cone_m3
        return 1 - (q_cone_m3 + dilation * q_flow) / q_exit_m3

    trials = []
    for r0 in r0_trials_m:
        p = fit_path(
            geometry, field, float(r0), z_nodes_m, discharge=discharge, to_outlet=to_outlet
        )
        trials.append((float(r0), p, dq(p.r_m, p.z_m)))
    chosen = min(trials, key=lambda tr: abs(tr[2]))
    cons, cons_dq = None, math.nan
    if constrained:
        cons = _constrained_path(geometry, field, chosen[1], dq, discharge, to_outlet)
        cons_dq = dq(cons.r_m, cons.z_m)
    return FCBAtTime(trials, chosen, cons, cons_dq)


def _constrained_path(geometry, field, best: PathFit, dq, discharge, to_outlet: bool) -> PathFit:
    """The path nearest the trial ``best`` whose FCB balances the volumes, ``dq(r, z) = 0``
    (Eq. (7.17)): F of Eq. (7.13) minimised by SLSQP under that equality, in units of the
    trial's speed and the radius bound."""
    z = best.z_m
    R = _radius_bound(geometry)
    n_r = len(z) - 1 if to_outlet else len(z)  # r_0 .. r_{n-1} (+ r_n if free)
    scale = np.concatenate([[best.v_z0], np.full(n_r, R)])

    def unpack(y):
        x = y * scale
        return x[0], np.concatenate([x[1:]] + ([[0.0]] if to_outlet else []))

    def F(y):
        v, r = unpack(y)
        c, m = path_times(geometry, field, v, r, z, 0.0, discharge, to_outlet)
        return float(np.sum((c - m) ** 2))

    y0 = np.concatenate([[best.v_z0], best.r_m[:n_r]]) / scale
    bounds = [(1e-3, 100.0)] + [(1e-4, 1.0)] * n_r
    res = minimize(
        F,
        y0,
        method="SLSQP",
        bounds=bounds,
        constraints=[{"type": "eq", "fun": lambda y: dq(unpack(y)[1], z)}],
        options={"ftol": 1e-10, "maxiter": 300},
    )
    if not res.success:
        raise InverseError(f"constrained FCB solve failed: {res.message}")
    v, r = unpack(res.x)
    c, m = path_times(geometry, field, v, r, z, 0.0, discharge, to_outlet)
    return PathFit(r, z, v, float(res.fun), m, c, res)


# ---------------------------------------------------------------- velocity profile, influx


def velocity_profile(
    geometry,
    field: ResidenceField,
    z_nodes_m,
    r0_m,
    T_s_s=None,
    discharge: Discharge | None = None,
    to_outlet: bool = True,
) -> tuple[np.ndarray, list[PathFit]]:
    """The downward speed at the level ``z_nodes_m[0]``: each radius's fitted ``v_z0``
    Eqs. (8.21)-(8.24).

    Parameters
    ----------
    geometry : the silo
    field : the residence-time field
    z_nodes_m : the levels, descending [m]
    r0_m : the radii [m]
    T_s_s : the stationary times at each radius, Eq. (8.23) [s] (None: 0)
    discharge : a varying rate (Eq. (7.21)); None: constant
    to_outlet : the paths end at the outlet (:func:`fit_path`)

    Returns
    -------
    speeds : numpy.ndarray
        [m/s] at each radius
    fits : list of PathFit
    """
    T_s = np.zeros(len(r0_m)) if T_s_s is None else np.asarray(T_s_s, float)
    fits = [
        fit_path(
            geometry,
            field,
            float(r),
            z_nodes_m,
            T_s=float(ts),
            discharge=discharge,
            to_outlet=to_outlet,
        )
        for r, ts in zip(r0_m, T_s)
    ]
    return np.array([f.v_z0 for f in fits]), fits


def influx(geometry, r_m, v_m_s) -> float:
    """Eq. (7.18), Eq. (8.25): the flux through a level inside a radius, by the trapezoid rule
    from the axis (the first point's speed held to r = 0).

    Parameters
    ----------
    geometry : the silo (half cylinder: ``int_0^r pi r v dr``; full: ``2 pi r``; planar:
        ``int v ds``)
    r_m : radii [m], increasing
    v_m_s : the downward speed at each [m/s]

    Returns
    -------
    float
        [m^3/s]
    """
    r = np.concatenate([[0.0], np.asarray(r_m, float)])
    v = np.concatenate([[v_m_s[0]], np.asarray(v_m_s, float)])
    return float(trapezoid(geometry.flux_weight(r) * v, r))


@dataclass(frozen=True)
class InfluxCheck:
    """Eqs. (7.19)-(7.20) at one time.

    Attributes
    ----------
    q_influx_m3_s : the influx through the level inside the FCB, Eq. (7.18) [m^3/s]
    q1_m3_s : that influx in the packed state, ``(1 - psi) q`` [m^3/s]
    relative_difference : ``|q_1 - q_exit| / q_exit`` [-]
    """

    q_influx_m3_s: float
    q1_m3_s: float
    relative_difference: float


@dataclass(frozen=True)
class FullyDeveloped:
    """Eq. (7.20)'s answer: ``time_s``, the first time within ``eps_q`` [-] of ``q_exit``
    (None when none qualifies), and every time's :class:`InfluxCheck` in ``checks`` [s ->]."""

    time_s: float | None
    checks: dict
    eps_q: float


def fully_developed_check(q_influx_m3_s: float, dilation: float, q_exit_m3_s: float) -> InfluxCheck:
    """Eqs. (7.19)-(7.20): ``q_1 = (1 - psi) q`` and ``|q_1 - q_exit| / q_exit``.

    Parameters
    ----------
    q_influx_m3_s : the influx through the level, Eq. (7.18) [m^3/s]
    dilation : psi [-]
    q_exit_m3_s : the discharge rate [m^3/s]

    Returns
    -------
    InfluxCheck
    """
    q1 = (1 - dilation) * q_influx_m3_s
    return InfluxCheck(q_influx_m3_s, q1, abs(q1 - q_exit_m3_s) / q_exit_m3_s)


def fully_developed_fcb(
    influx_by_time: dict, dilation: float, q_exit_m3_s: float, eps_q: float = 0.05
) -> FullyDeveloped:
    """Eq. (7.20): the first time whose influx through the chosen level, converted to the packed
    state, is within ``eps_q`` of ``q_exit``. The thesis does not state its ``eps_q``; 5 % is
    taken here (its 20 s check gave 3.4 %).

    Parameters
    ----------
    influx_by_time : time [s] -> the influx inside that time's FCB, Eq. (7.18) [m^3/s]
    dilation : psi [-]
    q_exit_m3_s : the discharge rate [m^3/s]
    eps_q : the relative tolerance [-]

    Returns
    -------
    FullyDeveloped
    """
    checks = {
        t: fully_developed_check(q, dilation, q_exit_m3_s)
        for t, q in sorted(influx_by_time.items())
    }
    first = next((t for t, c in checks.items() if c.relative_difference <= eps_q), None)
    return FullyDeveloped(first, checks, eps_q)
