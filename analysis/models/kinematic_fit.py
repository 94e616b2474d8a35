"""Fitting the kinematic constant B (and the top-layer thickness h_t) to residence times, and
the centre-line method (Zhang 1997, 5.3.1, 6.2-6.3; SPEC 4.4).

Every fit returns ``(params, scipy.optimize.OptimizeResult)`` and raises :class:`FitError`
when the optimiser fails or the parameters are not identifiable from the data.

- :func:`fit_engineering_model`: least squares of predicted (:func:`engineering_model.predict`)
  minus measured residence times over every recorded tracer of every test. A tracer the model
  keeps in the silo (it never leaves by the end) counts as leaving at the end of discharge.
- :func:`centre_line_B`: Mullins's centre-line method. In a semi-infinite bed a particle moves
  along ``s = s0 sqrt(z/z0)`` at a speed whose Gaussian factor is constant, so

  .. math::  T = \\tfrac{2}{3} z_0 / w(s_0, z_0) \\ \\text{(planar)}, \\qquad
             T = z_0 / (2 w(s_0, z_0)) \\ \\text{(axisymmetric)},

  i.e. ``T = (2/3) z0^1.5 sqrt(4 pi B) exp(s0^2/4Bz0) / Q`` and ``T = 2 pi B z0^2
  exp(r0^2/4Bz0) / q`` (with a varying rate, the same expressions give the volume discharged
  on the way, mapped to time through ``int q dt``). Fitted to the tracers nearest the outlet axis at each level, pooled
  (``B``) and per level (``B(z)``). ``method="kinematic"`` uses the wall-bounded field instead
  (no surface), for outlets near a wall.

Confidence intervals: ``cov = s^2 (J^T J)^-1`` at the solution, ``s^2`` the residual variance
with ``m - p`` degrees of freedom, 95 % intervals from Student's t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import partial

import numpy as np
from scipy.optimize import OptimizeResult, least_squares, minimize_scalar
from scipy.stats import t as student_t

from analysis.core.geometry import geometry_of
from analysis.core.tracer_groups import check_usable, distances
from analysis.models.discharge import Discharge
from analysis.models.engineering_model import predict, predict_top_layers
from analysis.models.kinematic import semi_infinite_velocity
from silo_io.experiment import Experiment
from silo_io.residence_table import ResidenceTable


class FitError(RuntimeError):
    """A fit did not converge or its parameters are not determined by the data."""


@dataclass(frozen=True)
class ModelInputs:
    """The engineering model's inputs an experiment records, the keyword arguments of
    :func:`~analysis.models.engineering_model.predict` beside B and h_t
    (``predict(..., **vars(inputs))``).

    Attributes
    ----------
    fill_height_m : the level fill height H [m]
    repose_deg : the top surface's angle of repose [deg]
    discharge : the discharge (:class:`~analysis.models.discharge.Discharge`)
    """

    fill_height_m: float
    repose_deg: float
    discharge: Discharge


def model_inputs(table: ResidenceTable, rate=None) -> ModelInputs:
    """The engineering model's inputs recorded with a table (its ``experiment`` header).

    Parameters
    ----------
    table : a table with an ``experiment`` header (fill height, repose, rate, discharge time)
    rate : a discharge rate [m^3/s] or a callable of time (e.g. Test PCB's Eq. (6.4)); None:
        the header's discharge record when it has one (smoothed by
        :meth:`Discharge.from_record`: a feeder's varying rate), else its mean rate

    Returns
    -------
    ModelInputs

    Raises
    ------
    FitError
        naming a header key the model needs and the table lacks
    """
    e = table.experiment
    for key in ("fill_height_m", "discharge_rate_m3_s", "discharge_time_s", "angle_of_repose_deg"):
        if getattr(e, key) is None:
            raise FitError(f"table experiment header: missing {key} (needed by the model)")
    return ModelInputs(e.fill_height_m, e.angle_of_repose_deg, discharge_of(e, rate))


def discharge_of(experiment: Experiment, rate=None) -> Discharge:
    """The discharge an experiment header describes (see :func:`model_inputs`).

    Parameters
    ----------
    experiment : the table's header
    rate : a rate override [m^3/s] or a callable of time (None: from the header)

    Returns
    -------
    Discharge
    """
    T = experiment.discharge_time_s
    if rate is not None:
        return Discharge(rate, T)
    rec = experiment.discharge_record
    if rec is not None:
        try:
            return Discharge.from_record(np.array(rec.t_s), np.array(rec.volume_m3), T)
        except ValueError:
            pass  # too short a record (a run of a few frames): the mean rate
    return Discharge(experiment.discharge_rate_m3_s, T)


def _recorded(table: ResidenceTable, fill_height_m: float) -> ResidenceTable:
    ok = np.isfinite(table.residence_s) & (table.z_m > 0) & (table.z_m <= fill_height_m)
    if ok.sum() == 0:
        raise FitError("no recorded residence times to fit")
    return table.select(ok)


def _intervals(res: OptimizeResult, names: list[str], scale: np.ndarray | None = None) -> dict:
    """Standard errors and 95 % half-widths of the free parameters; a parameter the fit left
    on a bound gets NaN (no interval: the data push it beyond the physical range) and is listed
    under ``at_bound``."""
    free = np.asarray(getattr(res, "active_mask", np.zeros(len(names))), int) == 0
    scale = np.ones(len(names)) if scale is None else np.asarray(scale, float)
    out = {f"{n}_stderr": math.nan for n in names} | {f"{n}_ci95": math.nan for n in names}
    out["at_bound"] = [n for n, f in zip(names, free) if not f]
    if not free.any():
        return out
    J = res.jac[:, free]
    names_free, scale = [n for n, f in zip(names, free) if f], scale[free]
    m, p = J.shape
    dof = m - p
    if dof <= 0:
        raise FitError(f"{m} residuals for {p} parameters: nothing left to estimate errors")
    JTJ = J.T @ J
    if np.linalg.cond(JTJ) > 1e14:
        raise FitError(
            f"parameters {', '.join(names_free)} are not identifiable from these "
            f"data (J^T J is singular)"
        )
    s2 = 2 * res.cost / dof
    se = np.sqrt(np.diag(np.linalg.inv(JTJ)) * s2) * scale
    tq = float(student_t.ppf(0.975, dof))
    out |= {f"{n}_stderr": float(e) for n, e in zip(names_free, se)}
    out |= {f"{n}_ci95": float(tq * e) for n, e in zip(names_free, se)}
    return out


def fit_engineering_model(
    table: ResidenceTable,
    geometry=None,
    *,
    fit_top_layer: bool = True,
    B0_m: float | None = None,
    top_layer0_m: float | None = None,
    rate=None,
    starts: int = 2,
    **model,
) -> tuple[dict, OptimizeResult]:
    """Fit ``B`` [m] (and ``h_t`` [m]) by least squares of the engineering model's residence
    times against the table's.

    Parameters
    ----------
    table : residence times (any geometry; its ``experiment`` header supplies H, beta, q, T)
    geometry : geometry object (default: from the table's header)
    fit_top_layer : fit h_t too (else it stays at ``top_layer0_m``)
    B0_m, top_layer0_m : starting values (default: the centre-line B, and H / 8)
    starts : with ``fit_top_layer``, least squares runs from this many of the best points of
        the profile scan (:func:`_scan_and_refine`: the capture events make the objective
        piecewise smooth, with local minima, so the scan, not the start, picks the basin)
    rate : discharge rate override (number or callable of t), e.g. Eq. (6.4)
    model : overrides of :func:`model_inputs` (``fill_height_m``, ``repose_deg``, ``discharge``)

    Returns
    -------
    params : ``B_m``, ``top_layer_m``, their ``_stderr`` and ``_ci95``, ``rms_s`` (root mean
        square residual [s]), ``n`` (tracers used), ``predicted_s`` and ``measured_s`` arrays,
        ``search`` (the scan: ``B_m``, ``top_layer_m``, ``rms_s`` per grid point, ``method``)
    result : the ``scipy.optimize.least_squares`` result
    """
    check_usable(table, "engineering-model fit")
    geometry = geometry or geometry_of(table)
    inputs = replace(model_inputs(table, rate), **model)
    data = _recorded(table, inputs.fill_height_m)
    t_end = inputs.discharge.t_end_s
    if B0_m is None:
        B0_m = centre_line_B(data, geometry, inputs)[0]["B_m"]
    h0 = inputs.fill_height_m / 8 if top_layer0_m is None else top_layer0_m

    def times(B, layers, rtol=1e-5):
        kw = dict(B_m=B, top_layers_m=layers, rtol=rtol) | vars(inputs)
        each = predict_top_layers(geometry, data.offset_m, data.z_m, **kw)
        return [np.where(np.isfinite(p.residence_s), p.residence_s, t_end) for p in each]

    # parameters in units of their starting values keep the problem well scaled
    H = inputs.fill_height_m
    if fit_top_layer:
        names, scale = ["B_m", "top_layer_m"], np.array([B0_m, h0])
        bounds = ([1e-3, 0.0], [100.0, H / h0])
        fun = _ResidualsAhead(times, scale, data.residence_s, bounds, DIFF_STEP)
    else:
        names, scale = ["B_m"], np.array([B0_m])

        def fun(x, rtol=1e-5):
            return times(x[0] * B0_m, [h0], rtol)[0] - data.residence_s

        bounds = ([1e-3], [100.0])

    scan = partial(_scan_costs, geometry, data, inputs, B0_m, h0, fit_top_layer)
    res, search = _scan_and_refine(fun, fit_top_layer, bounds, starts, len(data), scan)
    if res is None:
        raise FitError("engineering-model fit did not converge from any start of the scan")
    return _fit_params(res, search, names, scale, B0_m, h0, fit_top_layer, data), res


#: Relative step of the fits' forward-difference Jacobian (``least_squares(diff_step=)``): the
#: capture events make the times jump at small scales, so a step of 1 % of each parameter.
DIFF_STEP = 1e-2


def _jacobian_point(x: np.ndarray, i: int, rel_step: float, lb, ub) -> float:
    """Coordinate ``i`` of the point at which ``least_squares`` (``diff_step=rel_step``, the
    default '2-point' Jacobian, ``bounds=(lb, ub)``) evaluates column ``i`` of its Jacobian at
    ``x``: scipy's step rule (``scipy.optimize._numdiff``, 1.15-1.17), ``rel_step |x_i|`` in
    the direction of ``x_i``'s sign, reversed or cut to the farther bound where it would leave
    the bounds. At ``x_i = 0``, where scipy takes a step of the machine epsilon, it returns
    ``x_i`` (not foreseen). ``test_kinematic_fit`` checks the rule against scipy's."""
    xi = float(x[i])
    step = rel_step * (1.0 if xi >= 0 else -1.0) * abs(xi)
    if (xi + step) - xi == 0:
        return xi
    lower, upper = xi - lb[i], ub[i] - xi
    if not lb[i] <= xi + step <= ub[i]:
        if abs(step) <= max(lower, upper):
            step = -step
        else:
            step = upper if upper >= lower else -lower
    return xi + step


class _ResidualsAhead:
    """The residuals of the two-parameter fit, ``times(B, [h]) - measured`` at ``(B, h) = x *
    scale``, each point's times predicted together with those at the point where least
    squares' Jacobian will ask next for its h_t column (:func:`_jacobian_point`), which then
    costs nothing: both layers share the path solve and one root search
    (:func:`~analysis.models.engineering_model.predict_top_layers`, the same numbers as
    alone; issue 14 item 6). The point of the B column is predicted without a look-ahead
    (no Jacobian is taken there); any other point with one.

    Parameters
    ----------
    times : ``(B [m], layers [m], rtol) -> list of (n,) times [s]``
    scale : (2,) B and h_t of x = 1 [m]
    measured : (n,) the measured residence times [s]
    bounds : the fit's bounds on x, ``(lower, upper)``
    rel_step : least squares' ``diff_step``
    """

    def __init__(self, times, scale, measured, bounds, rel_step: float):
        self._times, self._scale, self._measured = times, scale, measured
        self._lb, self._ub, self._rel_step = bounds[0], bounds[1], rel_step
        self._ahead: dict = {}
        self._no_look = None

    def __call__(self, x, rtol: float = 1e-5) -> np.ndarray:
        x = np.asarray(x, float)
        key = (x.tobytes(), rtol)
        if key in self._ahead:
            return self._ahead.pop(key)
        B, h = x[0] * self._scale[0], x[1] * self._scale[1]
        if key == self._no_look:
            return self._times(B, [h], rtol)[0] - self._measured
        x_h, x_B = x.copy(), x.copy()
        x_h[1] = _jacobian_point(x, 1, self._rel_step, self._lb, self._ub)
        x_B[0] = _jacobian_point(x, 0, self._rel_step, self._lb, self._ub)
        self._no_look = (x_B.tobytes(), rtol)
        if x_h[1] == x[1]:
            self._ahead = {}
            return self._times(B, [h], rtol)[0] - self._measured
        now, ahead = self._times(B, [h, x_h[1] * self._scale[1]], rtol)
        self._ahead = {(x_h.tobytes(), rtol): ahead - self._measured}
        return now - self._measured


def _scan_costs(geometry, data, inputs, B0_m, h0, two_d: bool, grid) -> np.ndarray:
    """The profile scan's costs at :data:`SCAN_RTOL` over the ``grid`` points (B in units of
    ``B0_m``; with ``two_d`` h_t in units of ``h0``, else h_t = ``h0``), each B's top layers
    predicted together (:func:`predict_top_layers`: the same numbers as one at a time, at a
    fifth of the path integrations and root searches)."""
    costs = np.empty(len(grid))
    t_end = inputs.discharge.t_end_s
    for b in dict.fromkeys(grid[:, 0]):
        rows = np.nonzero(grid[:, 0] == b)[0]
        hs = grid[rows, 1] * h0 if two_d else [h0]
        kw = dict(B_m=b * B0_m, top_layers_m=hs, rtol=SCAN_RTOL) | vars(inputs)
        each = predict_top_layers(geometry, data.offset_m, data.z_m, **kw)
        for row, p in zip(rows, each, strict=True):
            r = np.where(np.isfinite(p.residence_s), p.residence_s, t_end) - data.residence_s
            costs[row] = 0.5 * float(r @ r)
    return costs


def _fit_params(res, search, names, scale, B0_m, h0, fit_top_layer, data) -> dict:
    """The fit's parameters, their intervals, the scan and the residuals (the ``params`` of
    :func:`fit_engineering_model`)."""
    params = dict(zip(names, (res.x * scale).tolist()))
    params.setdefault("top_layer_m", h0)
    params |= _intervals(res, names, scale)
    params["search"] = {
        "B_m": search["x"][:, 0] * B0_m,
        "top_layer_m": search["x"][:, 1] * h0 if fit_top_layer else np.full(len(search["x"]), h0),
        "rms_s": search["rms_s"],
        "method": search["method"],
    }
    return params | {
        "rms_s": float(np.sqrt(np.mean(res.fun**2))),
        "n": len(data),
        "predicted_s": res.fun + data.residence_s,
        "measured_s": data.residence_s,
        "offset_m": data.offset_m,
        "z_m": data.z_m,
    }


#: The profile scan of :func:`fit_engineering_model`: B over 1/4-4 x its start (log-spaced);
#: with h_t free, h_t at 1/4, 1/2, 1, 2, 4 x its start.
SCAN_B_FACTORS = np.geomspace(0.25, 4.0, 41)
SCAN_B_FACTORS_2D = np.geomspace(0.25, 4.0, 13)
SCAN_H_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)
#: Path-integration tolerance of the grid scan, which only picks the basins (the refinement
#: keeps the model's default 1e-5): on the tiny scenario's 65 tracers it moves a predicted time
#: by at most 6e-5 s and takes 40 % off a prediction (issue 14 item 6).
SCAN_RTOL = 1e-4


def _scan_and_refine(
    fun, two_d: bool, bounds, starts: int, n_residuals: int, scan_costs=None
) -> tuple[OptimizeResult | None, dict]:
    """Minimise ``0.5 |fun(x)|^2`` over scaled parameters ``x`` (1 = the start) so that the
    start does not decide the answer (issue 14 item 1). ``scan_costs``: the costs of the grid
    scan's points, ``(N, p) -> (N,)``, a cheaper evaluation for the scan alone (default:
    ``fun`` at each point).

    The capture events of the engineering model (a tracer caught by the top flow layer or the
    crater) make the residence times jump as B moves: the objective is piecewise smooth with
    several local minima (BDC1-3 at h_t = 0.1 m: 4.7, 6.3 and 7.3 mm; ``docs/models.md``), and
    a least-squares run stops in the basin it starts in. So: a profile scan over the grid
    (:data:`SCAN_B_FACTORS`, x :data:`SCAN_H_FACTORS` when h_t is free); with one parameter a
    bounded scalar search (``scipy.optimize.minimize_scalar``) between the neighbours of each of
    the scan's three lowest local minima, with two, least squares from the ``starts`` best grid points; then least
    squares from the best point found (it only takes steps that lower the cost) for the
    Jacobian the intervals need. Returns that result (None if no run converged) and the scan.
    """
    lo, hi = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    if two_d:
        grid = np.array([[b, h] for b in SCAN_B_FACTORS_2D for h in SCAN_H_FACTORS if h <= hi[1]])
    else:
        grid = SCAN_B_FACTORS[:, None]
    grid = np.clip(grid, lo, hi * 0.999)

    def cost(x) -> float:
        r = fun(np.asarray(x, float))
        return 0.5 * float(r @ r)

    costs = scan_costs(grid) if scan_costs else np.array([cost(x) for x in grid])
    order = np.argsort(costs, kind="stable")
    if two_d:
        picks = [grid[k] for k in order[: max(starts, 1)]]
        method = "grid scan of B x h_t, least squares from the best grid points"
    else:
        # each of the scan's lowest local minima (a basin can be narrower than the grid's
        # spacing: BDC1-3's lowest ends in a jump) refined between its neighbours
        c = np.concatenate([[np.inf], costs, [np.inf]])
        local = [k for k in order if c[k + 1] <= c[k] and c[k + 1] <= c[k + 2]][:3]
        picks = []
        for i in local:
            a, b = grid[max(i - 1, 0), 0], grid[min(i + 1, len(grid) - 1), 0]
            ms = minimize_scalar(
                lambda v: cost([v]), bounds=(a, b), method="bounded", options={"xatol": 1e-4}
            )
            picks.append(np.array([ms.x]) if ms.fun < costs[i] else grid[i])
        method = "profile scan of B, bounded scalar search around its three lowest minima"
    best = None
    for x0 in picks:
        r = least_squares(fun, x0, bounds=bounds, diff_step=DIFF_STEP, xtol=1e-6, ftol=1e-8)
        if r.success and (best is None or r.cost < best.cost):
            best = r
    search = {"x": grid, "rms_s": np.sqrt(2 * costs / max(n_residuals, 1)), "method": method}
    return best, search


def _axis_tracers(table: ResidenceTable) -> ResidenceTable:
    """At each level the recorded tracers nearest the outlet axis."""
    d = distances(table)
    keep = np.zeros(len(table), bool)
    for lv in np.unique(table.level):
        m = table.level == lv
        keep |= m & (d == d[m].min())
    return table.select(keep)


def _semi_infinite_volume(geometry, s0, z0, B):
    """Volume discharged while a particle travels from (s0, z0) to the outlet of a
    semi-infinite bed (the unit-rate time); a varying rate maps it to time."""
    if geometry.coordinates == "cartesian":
        w = semi_infinite_velocity("planar", s0, z0, 1.0 / geometry.scale, B)[1]
        return 2 / 3 * z0 / w
    w = semi_infinite_velocity("axisymmetric", s0, z0, 1.0 / geometry.scale, B)[1]
    return z0 / (2 * w)


def centre_line_B(
    table: ResidenceTable,
    geometry=None,
    inputs: ModelInputs | None = None,
    method: str = "semi-infinite",
    B0_m: float = 0.005,
) -> tuple[dict, OptimizeResult]:
    """The centre-line method: ``B`` from the tracers nearest the outlet axis (module docstring).

    Parameters
    ----------
    table : the markers, with an ``experiment`` header
    geometry : the silo (default: from the table's header)
    inputs : :func:`model_inputs` (default: the table's own)
    method : ``"semi-infinite"`` (closed form, the thesis's) or ``"kinematic"`` (the
        wall-bounded field, no surface, by :func:`engineering_model.predict`)
    B0_m : the fit's start [m] (the times grow monotonically with B, so the start does not
        matter: tested from 0.3 and 3 x the answer)

    Returns
    -------
    params : dict
        ``B_m``, ``B_m_stderr``, ``B_m_ci95`` [m], ``rms_s`` [s] and ``B_per_level`` (``z_m``,
        ``B_m`` of each level's fit [m])
    result : scipy.optimize.OptimizeResult
        the pooled fit's
    """
    check_usable(table, "centre-line B")
    geometry = geometry or geometry_of(table)
    inputs = inputs or model_inputs(table)
    axis = _axis_tracers(table.select(np.isfinite(table.residence_s)))
    if len(axis) == 0:
        raise FitError("no recorded tracers on the outlet axis")
    discharge = inputs.discharge

    def times(B, sel):
        if method == "semi-infinite":
            V = _semi_infinite_volume(geometry, axis.offset_m[sel], axis.z_m[sel], B)
            t = discharge.time_of(V)
            return np.where(np.isfinite(t), t, discharge.t_end_s)
        if method == "kinematic":
            return predict(
                geometry,
                axis.offset_m[sel],
                axis.z_m[sel],
                B_m=B,
                top_layer_m=0.0,
                surface=False,
                **vars(inputs),
            ).residence_s
        raise ValueError(f"method: expected semi-infinite or kinematic, got {method!r}")

    def fit(sel):
        T = axis.residence_s[sel]
        # one parameter, log B: the semi-infinite times grow monotonically with B (T = 2 pi B
        # z^2 / q, (2/3) z^1.5 sqrt(4 pi B) / Q), so the start B0_m does not matter (tested
        # from 0.3 and 3 x the answer, both methods)
        r = least_squares(
            lambda x: times(math.exp(x[0]), sel) - T, [math.log(B0_m)], xtol=1e-10, ftol=1e-12
        )
        if not r.success:
            raise FitError(f"centre-line fit did not converge: {r.message}")
        return r

    res = fit(np.ones(len(axis), bool))
    B = math.exp(res.x[0])
    params = {"B_m": B, "n": len(axis), "rms_s": float(np.sqrt(np.mean(res.fun**2)))}
    if len(axis) > 1:
        ci = _intervals(res, ["logB"])
        params |= {"B_m_stderr": B * ci["logB_stderr"], "B_m_ci95": B * ci["logB_ci95"]}
    else:
        params |= {"B_m_stderr": math.nan, "B_m_ci95": math.nan}
    z_lv, B_lv = [], []
    for lv in np.unique(axis.level):
        sel = axis.level == lv
        z_lv.append(float(axis.z_m[sel][0]))
        B_lv.append(math.exp(fit(sel).x[0]))
    params["B_per_level"] = {"z_m": np.array(z_lv), "B_m": np.array(B_lv)}
    return params, res
