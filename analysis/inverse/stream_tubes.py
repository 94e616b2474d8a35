"""Inverse analysis by stream tubes: a fan of non-crossing paths fitted jointly, valid for planar,
axisymmetric and eccentric flow (SPEC 4.5; the extension the thesis left as further work, 9.4).

**Why not one path at a time.** On a straight segment with parallel flow, continuity makes
``r w`` (axisymmetric) or ``w`` (planar) constant along the path (see
:mod:`analysis.inverse.single_path`). A planar path then cannot speed up as it converges, and
nothing ties neighbouring paths together. In real flow, continuity acts *between* paths: the
material between two streamlines keeps its flux.

**Derivation.** In steady incompressible flow let ``Psi`` be the flux between a reference
streamline and the one through ``(s, z)`` (planar: ``dPsi = w ds`` per unit depth; axisymmetric:
``dPsi = 2 pi f r w dr``, with ``f`` the share of the full cylinder, 1/2 for the half). A
particle's transit time from height ``z`` to the outlet along its streamline is

.. math::  \\tau(\\Psi, z) = \\int_0^z \\frac{dz'}{w} = \\int_0^z \\frac{\\partial A}{\\partial \\Psi} dz'
           = \\frac{\\partial V(\\Psi, z)}{\\partial \\Psi},

where ``A(Psi, z)`` is the cross-section (planar: width times depth; axisymmetric: ``f pi r^2``)
between the reference streamline and ``Psi`` at height ``z`` and ``V`` the volume below ``z``
inside it (``w = dPsi/dA``). Discretised with ``J`` tubes between streamlines
``Psi_0 < ... < Psi_J`` carrying fluxes ``dPsi_j``:

.. math::  \\tau_{j-1/2}(z) = V_j(z) / \\Delta\\Psi_j, \\qquad  w_j(z) = \\Delta\\Psi_j / A_j(z),

``V_j`` the tube's volume below ``z`` (second-order accurate at the tube's middle flux). The
fluxes sum to the flowing solid's volume rate, the dilation-corrected discharge rate
``q_exit / (1 - psi)`` Eq. (7.19). The unknowns are the streamlines' offsets at the marker levels
(the fan's shape); non-crossing is built in by writing them as cumulative sums of positive
widths (axisymmetric: of positive areas). The residuals are, at every level and streamline,
each tube's transit time ``V_j / dPsi_j`` (a flux mean over the tube) minus the flux mean of
the measured ``T(s, z) - T_s`` across it (five equal-flux samples; the speed is uniform across
a tube, so a flux maps linearly to an offset, or to ``r^2``), relative to that time (the
outer tubes' long times would otherwise outweigh the core). That is one residual per tube and
level: the axisymmetric fan is determined; the planar fan has one unknown more per level
(its lateral position), which a weak curvature penalty on the streamlines settles. Solved with
``scipy.optimize.least_squares``.

**Tube volumes.** Between marker levels the offsets are linear in ``z`` (trapezoid). Below the
lowest level the streamlines converge on the outlet (uniform outflow across it; a point for a
point outlet) as in a semi-infinite bed, ``s ~ sqrt(z)`` planar, ``r^2 ~ z`` axisymmetric, so
the bottom piece is ``z_1 (A_0 + 2 A_1)/3`` (planar) and ``z_1 (A_0 + A_1)/2`` (axisymmetric).

**Eccentric outlets.** The planar fan spans both sides of the outlet with its own left and right
edges, so an off-centre outlet gives an asymmetric fan; the walls bound it.

**Outputs.** The streamlines (the fan's edges are the FCB of the steady core), the speed in each
tube at each level (the velocity profile), and the fit's residuals.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np
from scipy import stats
from scipy.optimize import OptimizeResult, least_squares

from analysis.core.batched import BatchedSteps
from analysis.core.stall import STALLED, StallStop
from analysis.inverse.fan_shape import shape_expansion
from analysis.inverse.residence_field import ResidenceField
from analysis.methods.intervals import FcbInterval


class StreamTubeError(RuntimeError):
    """The stream-tube fit failed."""


@dataclass
class StreamTubeFit:
    """The fitted stream tubes (levels ascending, ``K`` levels, ``J`` tubes).

    Attributes
    ----------
    z_m : (K,) marker levels [m]
    streamlines_m : (K, J+1) streamline offsets [m] (planar signed; axisymmetric radii, the
        first the axis)
    flux : (J,) tube fluxes [m^3/s; planar m^2/s x depth]
    speed_m_s : (K, J) mean downward speed in each tube [m/s]; inf in a tube squeezed to zero width
    mid_m : (K, J) tube middles (planar: mean offset; axisymmetric: the radius halving the area)
    transit_s, measured_s : (K, J) model and measured (flux-mean) times of the tubes [s]
    result : scipy OptimizeResult
    residuals : the fit's residual function of its parameters, ``(n,) -> (m,)`` or a batch
        ``(P, n) -> (P, m)``, from which :meth:`edge_interval` takes its Jacobian
    start_costs : start factor (of ``B0_m``) -> the cost that start's least squares ended
        at (:func:`fit_stream_tubes` keeps the lowest)
    expansion : (n, n_shape) the linear map from a shaped fan's parameters to the fan's
        (:func:`fit_stream_tubes`'s ``degree``), None for a fan free at every level;
        ``result.x`` holds the fan's parameters either way
    """

    z_m: np.ndarray
    streamlines_m: np.ndarray
    flux: np.ndarray
    speed_m_s: np.ndarray
    mid_m: np.ndarray
    transit_s: np.ndarray
    measured_s: np.ndarray
    result: OptimizeResult
    residuals: Callable = field(repr=False, compare=False)
    planar: bool = True
    start_costs: dict | None = None
    expansion: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def converged(self) -> bool:
        """True when the optimiser met its tolerances (not when it ran out of evaluations or
        stalled, :data:`STALL`)."""
        return bool(self.result.success)

    @property
    def fcb_m(self) -> dict[str, np.ndarray]:
        """The fan's edges at each level: ``left``/``right`` (planar) or ``radial``."""
        if not self.planar:
            return {"radial": self.streamlines_m[:, -1]}
        return {"left": self.streamlines_m[:, 0], "right": self.streamlines_m[:, -1]}

    def edge_interval(self, level: float = 0.9) -> FcbInterval:
        """An interval on the fan's edges (:attr:`fcb_m`), linearised at the fit.

        The parameters' covariance is ``s^2 (J^T J)^+`` with ``J`` the fit's Jacobian
        (:func:`one_sided_jacobian` of :attr:`residuals` at the fit) and
        ``s^2 = sum(r^2) / (m - n)`` the residual scatter (relative time residuals and the
        smoothing penalties, ``m`` of them, ``n`` parameters); an edge's variance is ``g^T C g``
        with ``g`` its gradient in the parameters (planar: the left edge is a parameter, the right
        one the left edge plus the tubes' widths ``exp(x)``; axisymmetric: ``r = sqrt(sum exp(x))``),
        and the interval is the edge +- Student's ``t`` quantile x its standard deviation, clipped
        to the walls. It is the cheap alternative to a bootstrap over markers (a refit per
        resample: 0.9 s each); the scorecard measures whether it holds the truth as often as it
        says.

        Parameters
        ----------
        level : the interval's nominal coverage [-]

        Returns
        -------
        FcbInterval
            distances from the axis [m] at the fan's levels
        """
        res = self.result
        K = len(self.z_m)
        x = np.asarray(res.x, float).reshape(K, -1)
        jac = one_sided_jacobian(self.residuals, res.x, batched=True)
        E = self.expansion
        if E is not None:  # a shaped fan: its own parameters' covariance, mapped to the fan's
            jac = jac @ E
        m, n = jac.shape
        dof = max(m - n, 1)
        cov = (2 * float(res.cost) / dof) * np.linalg.pinv(jac.T @ jac)
        if E is not None:
            cov = E @ cov @ E.T
        n = cov.shape[0]
        q = float(stats.t.ppf(0.5 + level / 2, dof))
        per = x.shape[1]
        lo, hi = {}, {}
        for branch, edge in self.fcb_m.items():
            grad = np.zeros((K, n))
            for k in range(K):
                cols = slice(k * per, (k + 1) * per)
                if not self.planar:
                    grad[k, cols] = np.exp(x[k]) / (2 * max(edge[k], 1e-12))
                elif branch == "left":
                    grad[k, k * per] = 1.0
                else:
                    grad[k, cols] = np.concatenate([[1.0], np.exp(x[k, 1:])])
            sd = np.sqrt(np.maximum(np.einsum("kn,nm,km->k", grad, cov, grad), 0.0))
            lo[branch] = np.abs(edge) - q * sd
            hi[branch] = np.abs(edge) + q * sd
        return FcbInterval(np.asarray(self.z_m, float), lo, hi, f"linearised {level:.0%}")


#: Relative step of :func:`one_sided_jacobian` (of ``max(1, |x|)``): far above rounding, and
#: both 1e-6 and 1e-4 give an interval that a 1e-15 change of the times leaves alone
#: (model-silo-concentric, session 14); 1e-6 keeps the linearisation local.
JACOBIAN_STEP = 1e-6


def one_sided_jacobian(
    fun: Callable, x, rel_step: float = JACOBIAN_STEP, batched: bool = False
) -> np.ndarray:
    """The Jacobian of ``fun`` at ``x`` from forward and backward differences, taking entry by
    entry the one of smaller magnitude.

    The fan's residuals sample the jump-mode residence field, whose level profiles jump (two
    nodes one float apart): a difference whose step crosses a jump is the jump over the step,
    not a slope (seen at 1e7 against 1e4 in the same column), and whether the optimiser's own
    forward difference (``result.jac``) crosses one is decided by the last bits of the data.
    On model-silo-concentric a 1e-15 relative change of every time moved the linearised
    interval's width from 7.9 to 26.8 d at the same fit; the one-sided choice gives 27.8 d
    for both. Of the two one-sided slopes, the one that does not cross a jump is smaller.

    Parameters
    ----------
    fun : residuals, ``(n,) -> (m,)``
    x : (n,) the point
    rel_step : step per parameter, relative to ``max(1, |x_i|)``
    batched : ``fun`` takes a batch ``(P, n) -> (P, m)`` (all the steps in two calls)

    Returns
    -------
    numpy.ndarray
        (m, n)
    """
    x = np.asarray(x, float)
    f0 = np.asarray(fun(x), float)
    h = rel_step * np.maximum(1.0, np.abs(x))
    up, down = x + np.diag(h), x - np.diag(h)  # row i: parameter i stepped
    if batched:
        f_up, f_down = (np.asarray(fun(p), float) for p in (up, down))
    else:
        f_up = np.array([fun(p) for p in up], float)
        f_down = np.array([fun(p) for p in down], float)
    idx = np.arange(len(x))
    fwd = (f_up - f0).T / (up[idx, idx] - x)
    bwd = (f0 - f_down).T / (x - down[idx, idx])
    return np.where(np.abs(fwd) <= np.abs(bwd), fwd, bwd)


def _areas(geometry, lines: np.ndarray) -> np.ndarray:
    """Tube cross-sections (K, J) from streamline offsets (K, J+1)."""
    return geometry.area_between(lines[..., :-1], lines[..., 1:])


def _outlet_lines(geometry, psi_frac: np.ndarray) -> np.ndarray:
    """Streamline offsets at z = 0: uniform outflow across the outlet."""
    return geometry.outlet_offsets(psi_frac)


def tube_volumes(geometry, z: np.ndarray, lines: np.ndarray, psi_frac: np.ndarray) -> np.ndarray:
    """The volumes of the tubes below each level (module docstring).

    Parameters
    ----------
    geometry : the silo
    z : (K,) level heights [m]
    lines : (..., K, J + 1) the streamlines' offsets at each level [m] (any leading axes: a
        batch of fans)
    psi_frac : (J + 1,) the streamlines' cumulative shares of the flux [-]

    Returns
    -------
    numpy.ndarray
        (..., K, J) [m^3; planar m^2 x depth]
    """
    A = _areas(geometry, lines)
    A0 = _areas(geometry, _outlet_lines(geometry, psi_frac)[None, :])[0]
    if geometry.coordinates == "cartesian":
        # A^2 linear in z (a Gaussian widening over the outlet's width): int_0^z1 A dz
        a0, a1 = np.minimum(A0, A[..., 0, :]), A[..., 0, :]
        den = a1**2 - a0**2
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(
                den > 1e-12 * np.maximum(a1**2, 1e-300),
                2 / 3 * (a1**3 - a0**3) / np.where(den > 0, den, 1.0),
                a1,
            )
        bottom = z[0] * ratio  # -> a1 as a0 -> a1 (a tube as wide as its outlet share)
    else:
        bottom = z[0] * (A0 + A[..., 0, :]) / 2
    steps = (z[1:] - z[:-1])[:, None] * (A[..., 1:, :] + A[..., :-1, :]) / 2
    bottom = bottom[..., None, :]
    return np.concatenate([bottom, bottom + np.cumsum(steps, axis=-2)], axis=-2)


def _interp_to_lines(tau_mid: np.ndarray, psi_mid: np.ndarray, psi_q: np.ndarray) -> np.ndarray:
    """Per row, linear in Psi through the tube middles, extrapolated linearly beyond the first
    and the last middle."""
    out = np.array([np.interp(psi_q, psi_mid, row) for row in tau_mid])
    lo, hi = psi_q < psi_mid[0], psi_q > psi_mid[-1]
    s0 = (tau_mid[:, 1] - tau_mid[:, 0]) / (psi_mid[1] - psi_mid[0])
    s1 = (tau_mid[:, -1] - tau_mid[:, -2]) / (psi_mid[-1] - psi_mid[-2])
    out[:, lo] = tau_mid[:, :1] + s0[:, None] * (psi_q[lo] - psi_mid[0])[None, :]
    out[:, hi] = tau_mid[:, -1:] + s1[:, None] * (psi_q[hi] - psi_mid[-1])[None, :]
    return out


def _initial_lines(geometry, z, psi_frac, B0: float, flux_share: float) -> np.ndarray:
    """Semi-infinite streamlines of the kinematic field for a constant ``B0``: the Gaussian's
    flux quantiles at each level (a start for the fit)."""
    from scipy.special import erfinv

    sig = np.sqrt(2 * B0 * z)[:, None]
    if geometry.coordinates == "cartesian":
        lo, hi = geometry.wall_offsets_m
        u = (1 - flux_share) / 2 + flux_share * psi_frac  # cumulative share
        s = sig * math.sqrt(2) * erfinv(np.clip(2 * u - 1, -0.999999, 0.999999))[None, :]
        return np.clip(s, lo * 0.999, hi * 0.999)
    # axisymmetric: share inside r is 1 - exp(-r^2 / 4Bz)
    u = flux_share * psi_frac
    r = np.sqrt(-4 * B0 * z[:, None] * np.log(np.clip(1 - u[None, :], 1e-12, 1.0)))
    return np.minimum(r, geometry.outer_wall_m * 0.999)


def centre_line_B0(geometry, field: ResidenceField, rate: float) -> float:
    """A starting kinematic constant from the field's times above the outlet, by the semi-infinite
    centre-line relations (median over the levels): axisymmetric ``B = T q / (2 pi f z^2)``,
    planar ``B = (3 T Q / (2 z^1.5))^2 / (4 pi)``.

    Parameters
    ----------
    geometry : the silo
    field : the residence-time field
    rate : the geometry's discharge rate [m^3/s; planar m^2/s]

    Returns
    -------
    float
        B [m]
    """
    T0 = np.array([field.level_profile(k, [0.0])[0] for k in range(len(field.z_m))])
    z = field.z_m
    if geometry.coordinates == "cartesian":
        B = (1.5 * T0 * (rate / geometry.scale) / z**1.5) ** 2 / (4 * math.pi)
    else:
        B = T0 * (rate / geometry.scale) / (2 * math.pi * z**2)
    return float(np.median(B[np.isfinite(B) & (B > 0)]))


def fit_stream_tubes(
    geometry,
    field: ResidenceField,
    flux_total: float,
    *,
    n_tubes: int = 8,
    B0_m: float | None = None,
    flux_share: float = 1.0,
    stationary_s=None,
    smoothing: float = 0.3,
    max_nfev: int = 2000,
    starts=None,
    tube_mean: str = "sampled",
    planar_shares: str = "equal",
    degree: int | None = None,
) -> StreamTubeFit:
    """Fit a fan of stream tubes to a residence-time field.

    Parameters
    ----------
    geometry : any :class:`~analysis.core.geometry.Geometry` (planar, axisymmetric, half cylinder)
    field : the residence-time field on the marker levels (:class:`ResidenceField`)
    flux_total : the fan's total flux [m^3/s; planar m^2/s per depth]: ``q_exit / (1 - psi)``
        for real data; a share of the rate when the fan leaves the outermost flow out
    n_tubes : the tubes in the fan
    B0_m : kinematic constant for the starting fans [m] (default: :func:`centre_line_B0`)
    starts : factors of ``B0_m``, one starting fan each (default :data:`START_FACTORS`, the
        centre-line fan); least squares runs from each and the lowest cost is kept (the
        answer depends on the start, and the lowest is not the nearest the truth: issue 14
        item 1, not met, :data:`START_FACTORS`)
    flux_share : the share of the flow the fan holds, used only to shape the starting fan [-]
    stationary_s : optional ``f(s, z) -> T_s`` [s], the time a particle stood still Eq. (7.15)
    smoothing : weight of the streamlines' curvature penalty (0: none)
    max_nfev : evaluation budget; a fit that runs out of it or stalls has ``converged`` False
    tube_mean : how a tube's measured time is averaged across it, one of :data:`TUBE_MEANS`:
        ``"sampled"`` (the default), the mean at five equal-flux points; ``"exact"``, the
        exact flux mean (:meth:`ResidenceField.level_mean`)
    planar_shares : a planar fan's flux shares, one of :data:`PLANAR_SHARES`: ``"equal"``
        (the default) or ``"cosine"``, thinner tubes at both edges (an axisymmetric fan's are
        always finer at its outer edge, :meth:`_Fan.flux_fractions`)
    degree : None (the default), every level's parameters free; ``D``, a shaped fan, each
        parameter a polynomial of degree ``D`` in height
        (:func:`~analysis.inverse.fan_shape.shape_expansion`), each start projected onto the
        shapes (it can cross a wall). Measured, not the default (``docs/uncertainty.md``)

    Returns
    -------
    StreamTubeFit
    """
    _check_choice("tube_mean", tube_mean, TUBE_MEANS)
    _check_choice("planar_shares", planar_shares, PLANAR_SHARES)
    z = np.asarray(field.z_m, float)
    fan = _Fan(geometry, len(z))
    psi_frac = fan.flux_fractions(int(n_tubes), planar_shares)
    dpsi = flux_total * np.diff(psi_frac)
    if B0_m is None:
        B0_m = centre_line_B0(geometry, field, flux_total / max(flux_share, 1e-9))

    def model(lines):
        return tube_volumes(geometry, z, lines, psi_frac) / dpsi[None, :]

    tube_means = partial(fan.tube_means, field, z, tube_mean=tube_mean, stationary_s=stationary_s)

    def resid(x):
        """(n,) or a batch (P, n) of parameters -> (m,) or (P, m) residuals."""
        lines = fan.lines(x)
        T = tube_means(lines)
        # relative residuals: the long times of the outer tubes would otherwise dominate
        r = [(model(lines) - T) / np.maximum(np.abs(T), 1e-9)] + fan.penalties(lines, smoothing)
        return np.concatenate([p.reshape(np.shape(x)[:-1] + (-1,)) for p in r], axis=-1)

    x0s = {
        float(k): fan.parameters(_initial_lines(geometry, z, psi_frac, k * B0_m, flux_share))
        for k in (START_FACTORS if starts is None else starts)
    }
    E = None if degree is None else shape_expansion(z, len(next(iter(x0s.values()))), degree)
    res, start_costs = _lowest_cost(resid, x0s, max_nfev, E)
    # the walls hold the fan through a stiff penalty: clip its last micrometres of overshoot
    lines = np.clip(fan.lines(res.x), fan.lo_wall, fan.hi_wall)
    with np.errstate(divide="ignore"):  # a tube squeezed to zero width: inf, not a warning;
        speed = dpsi[None, :] / _areas(geometry, lines)  # the scorecard calls it degenerate
    fitted, measured = model(lines), tube_means(lines)
    mids = fan.middles(lines)
    return StreamTubeFit(
        z, lines, dpsi, speed, mids, fitted, measured, res, resid, fan.planar, start_costs, E
    )


def _check_choice(key: str, value: str, choices: tuple) -> None:
    if value not in choices:
        raise ValueError(f"{key}: expected one of {choices}, got {value!r}")


def _lowest_cost(
    resid, x0s: dict, max_nfev: int, expansion: np.ndarray | None = None
) -> tuple[OptimizeResult, dict]:
    """Least squares of ``resid`` from each start of ``x0s`` (key -> parameters); returns the
    best result (a start that met its tolerances beats one that stalled or ran out of
    evaluations, then the lower cost) and key -> the cost each start ended at (NaN if it
    failed). A fit crawling along a flat valley is stopped (:data:`STALL`). With an
    ``expansion`` (:func:`~analysis.inverse.fan_shape.shape_expansion`) the fit runs in the
    shape's parameters, each start projected onto them, and the result's ``x`` is the fan's
    (its ``jac`` and ``grad`` stay the shape's)."""
    if expansion is not None:
        E, fan_resid = expansion, resid
        x0s = {k: np.linalg.pinv(E) @ x for k, x in x0s.items()}  # least-squares projection

        def resid(a):
            return fan_resid(a @ E.T)

    res, costs = None, {}
    for k, x0 in x0s.items():
        stall = StallStop(*STALL)
        r = least_squares(
            resid,
            x0,
            x_scale="jac",
            xtol=1e-8,
            ftol=1e-10,
            max_nfev=max_nfev,
            workers=BatchedSteps(resid),  # the Jacobian's columns in one call of resid
            callback=stall,
        )
        if r.status == STALLED:
            r.message = stall.message
        ended = r.status >= 0 or r.status == STALLED
        costs[k] = float(r.cost) if ended else math.nan
        if ended and (res is None or (r.success, -r.cost) > (res.success, -res.cost)):
            res = r
    if res is None:
        raise StreamTubeError(f"stream-tube fit failed from every start: {r.message}")
    if expansion is not None:
        res.x = expansion @ res.x
    return res, costs


#: Starting fans of :func:`fit_stream_tubes`, as factors of the centre-line ``B0``: the
#: centre-line fan alone. A multi-start was measured and is not the default: over 0.1-2 x B0
#: on seed 1 of the tiny, shallow, concentric and eccentric scenarios the starts end at costs
#: 2-7 x apart, and the lowest is no nearer the truth FCB (tiny 5.3 d against 4.5 d from
#: B0, shallow 14.7 against 13.0, eccentric 28.3 against 32.0; cosine shares). With equal
#: shares (session 16) the lowest-cost fan recovers exact kinematic times of an eccentric
#: outlet, but over the 31 cached DEM runs it is nearer the truth on some scenarios and
#: farther on others (model-silo-concentric 12.4 d against B0's 8.9, disk-bed-eccentric 19.1
#: against 24.9). The objective, not the search, leaves the outer tubes loose
#: (``docs/inverse.md``). A noisy record can also leave a flat valley the optimiser crawls
#: along; :data:`STALL` ends that. Eight starts on 29 runs: ``benchmarks/fan_starts.py``.
START_FACTORS = (1.0,)

#: The fan's stall stop (:class:`~analysis.core.stall.StallStop`): ``(window, rtol)``, the
#: fit ends once 20 iterations lowered its cost by less than 1e-6 of it. A crawl lowers it
#: by about 1e-8 of it an iteration (default scenario, seed 1); a fit on its way down, by
#: 1e-4 or more (the slowest stretch seen before a fan's fall, 7.78 to 7.74 over 30
#: iterations).
STALL = (20, 1e-6)


def _sample_means(values: np.ndarray, J: int) -> np.ndarray:
    """(..., K, J * samples) values at :data:`_TUBE_SAMPLES` -> (..., K, J) their means per
    tube."""
    return values.reshape(values.shape[:-1] + (J, len(_TUBE_SAMPLES))).mean(axis=-1)


#: How :func:`fit_stream_tubes` can average a tube's measured time: ``"sampled"``, the mean at
#: five equal-flux points, steps by a fifth of the jump as a point crosses the jump-mode
#: field's jump; ``"exact"``, the exact flux mean, is continuous there. ``"exact"`` was measured
#: against ``"sampled"`` in session 15 (``benchmarks/fan_jitter.py --tube-mean``, every time x
#: 1 +- 1e-15, 1 + 1e-13, 1 + 1e-11): on tall-silo seed 3 the edge error was 2.01 d for every
#: copy (sampled: 0.27-2.01 d), on seed 1 it spread over 1.48-2.10 d at costs 0.11-0.26
#: (sampled: 2.01-2.23 d), and on the manufactured planar eccentric field a core tube's speed
#: was 12.6 % off (sampled: at most 10.4 %). Continuity removed the trust region's collapse
#: at the jump, not the objective's separate minima, which the copies still fall into by
#: their last bits (``docs/uncertainty.md``, item 1).
TUBE_MEANS = ("sampled", "exact")

#: How :func:`fit_stream_tubes` can share a planar fan's flux between its tubes. Session 16
#: fitted every cached validation run (31 runs of 11 scenarios) with both, each run's times
#: also x (1 + 1e-15) and x (1 + 1e-13): with ``"cosine"`` (4 tubes, the outer two 15 % of
#: the flux each) the copies' edge errors spread by up to 4.3 d (model-silo-shallow, 4.2 d
#: model-silo-concentric); with ``"equal"`` by at most 0.01 d on 9 of the 11 scenarios (0.38
#: d model-silo-eccentric, 0.22 d mass-flow-hopper). The edge errors are within about 15 %
#: of the cosine fan's either way, better on some scenarios and worse on others, and fewer
#: tubes collapse (``docs/uncertainty.md``, item 1). The start still matters, with either.
PLANAR_SHARES = ("equal", "cosine")

#: where a tube's flux-mean measured time is sampled: five equal-flux points across it
#: (inside a tube the speed is uniform, so a flux maps linearly to an offset, or to r^2)
_TUBE_SAMPLES = (np.arange(5) + 0.5) / 5


class _Fan:
    """The fan's parametrisation on ``K`` levels: planar, each level's left edge and its
    tubes' log widths; axisymmetric, the log increments of r^2 (tube areas)."""

    def __init__(self, geometry, K: int):
        self.geometry, self.K = geometry, K
        self.planar = geometry.coordinates == "cartesian"
        lo, hi = geometry.wall_offsets_m
        self.lo_wall, self.hi_wall = (lo, hi) if self.planar else (0.0, geometry.outer_wall_m)
        self.half_m = hi - lo if self.planar else geometry.radius_m

    def flux_fractions(self, J: int, planar_shares: str = "equal") -> np.ndarray:
        """The ``J + 1`` tube boundaries as shares of the fan's flux: a planar fan's equal
        (``planar_shares`` ``"equal"``) or finer at both edges (``"cosine"``); an
        axisymmetric fan's finer at its outer edge, where the transit time changes fastest
        across the flow (the thesis's half cylinder; equal shares there are not measured)."""
        j = np.arange(J + 1) / J
        if not self.planar:
            return np.sin(np.pi * j / 2)
        return j if planar_shares == "equal" else (1 - np.cos(np.pi * j)) / 2

    def parameters(self, lines: np.ndarray) -> np.ndarray:
        if self.planar:
            widths = np.log(np.maximum(np.diff(lines, axis=1), 1e-9))
            return np.concatenate([lines[:, :1], widths], axis=1).ravel()
        return np.log(np.maximum(np.diff(lines**2, axis=1), 1e-12)).ravel()

    def lines(self, x: np.ndarray) -> np.ndarray:
        """(..., n) parameters -> (..., K, J + 1) streamline offsets (leading axes: a batch)."""
        x = x.reshape(x.shape[:-1] + (self.K, -1))
        if self.planar:
            return np.concatenate(
                [x[..., :1], x[..., :1] + np.cumsum(np.exp(x[..., 1:]), axis=-1)], axis=-1
            )
        zeros = np.zeros(x.shape[:-1] + (1,))
        return np.sqrt(np.concatenate([zeros, np.cumsum(np.exp(x), axis=-1)], axis=-1))

    def middles(self, lines: np.ndarray) -> np.ndarray:
        if self.planar:
            return (lines[:, :-1] + lines[:, 1:]) / 2
        return np.sqrt((lines[:, :-1] ** 2 + lines[:, 1:] ** 2) / 2)

    def samples(self, lines: np.ndarray) -> np.ndarray:
        a, b = lines[..., :-1, None], lines[..., 1:, None]
        f = _TUBE_SAMPLES[None, None, :]
        pts = a + f * (b - a) if self.planar else np.sqrt(a**2 + f * (b**2 - a**2))
        return pts.reshape(lines.shape[:-1] + (-1,))

    def tube_means(
        self, field: ResidenceField, z, lines: np.ndarray, tube_mean: str, stationary_s=None
    ) -> np.ndarray:
        """(..., K, J) each tube's measured flux-mean time [s] (:func:`fit_stream_tubes`'s
        ``tube_mean``), less the time a particle stood still Eq. (7.15), at the samples either
        way (leading axes: a batch of fans)."""
        J = lines.shape[-1] - 1
        pts = self.samples(lines)
        still = None if stationary_s is None else stationary_s(pts, z[:, None] * np.ones_like(pts))
        if tube_mean == "exact":
            T = np.stack(
                [
                    field.level_mean(k, lines[..., k, :-1], lines[..., k, 1:], not self.planar)
                    for k in range(self.K)
                ],
                axis=-2,
            )
            return T if still is None else T - _sample_means(still, J)
        T = np.stack([field.level_profile(k, pts[..., k, :]) for k in range(self.K)], axis=-2)
        return _sample_means(T if still is None else T - still, J)

    def penalties(self, lines: np.ndarray, smoothing: float) -> list[np.ndarray]:
        """Curvature penalties and the stiff wall penalty of the residual vector (arrays with
        the batch's leading axes, flattened by the caller)."""
        r = []
        if self.K > 2 and smoothing > 0:
            # a weak curvature penalty, level to level, on every streamline (in silo widths)
            # and on every tube's log-width (so on its log-speed): it settles the one
            # direction per level the times leave free, and keeps speeds from zig-zagging
            r.append(smoothing * (np.diff(lines, 2, axis=-2) / self.half_m))
            logA = np.log(np.maximum(_areas(self.geometry, lines), 1e-300))
            r.append(smoothing * 0.1 * np.diff(logA, 2, axis=-2))
        over = np.concatenate(
            [
                np.maximum(lines[..., -1] - self.hi_wall, 0.0),
                np.maximum(self.lo_wall - lines[..., 0], 0.0),
            ],
            axis=-1,
        )
        return r + [1e4 * over]
