"""The thesis's time-dependent FCB Eqs. (7.16)-(7.17) carried to planar data, so the scorecard can
measure how it does there.

In a planar silo the FCB at time ``T'`` has two branches. Each is fitted as the thesis fits
one: a single path (:func:`analysis.inverse.single_path.fit_path`, planar form, which has a
constant speed on each straight segment) from a start on the top level. The two starts are
one trial parameter, the same fraction ``f`` of each side's distance to its wall, so an
eccentric outlet keeps its asymmetry. ``Q_flow`` is the area between the two paths up to
their top nodes, closed by straight lines to the crater's rims on each side and by the
initial surface, less the crater. The volume balance ``Q_exit = Q_cone + psi Q_flow``
chooses ``f``: the trial with the smallest ``|dQ| / Q_exit``, refined by bisection on the sign
change of ``dQ`` when the scan brackets one.

The planar single path cannot converge and speed up towards the outlet
(``tests/unit/analysis/inverse/test_inverse.py``), so this is the thesis's method as it would be applied, not a
valid planar model: the scorecard shows what it gives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from analysis.inverse.residence_field import ResidenceField
from analysis.inverse.single_path import InverseError, PathFit, fit_path
from analysis.models.engineering_model import Crater


def planar_flow_volume(
    geometry, left: PathFit, right: PathFit, H: float, crater_depth: float, repose_deg: float
) -> float:
    """The area inside the two branches of a planar FCB (module docstring), crater included.

    Parameters
    ----------
    geometry : a planar geometry
    left, right : the two branches' fitted paths (:class:`~analysis.inverse.single_path.PathFit`)
    H : the initial surface's height [m]
    crater_depth : the crater apex's depth below it [m]
    repose_deg : the crater's angle [deg]

    Returns
    -------
    float
        [m^2 x depth]
    """
    t = math.tan(math.radians(repose_deg))
    lo, hi = geometry.wall_offsets_m
    rims = {"left": -min(crater_depth / t, abs(lo)), "right": min(crater_depth / t, hi)}
    z_rim = {k: H - crater_depth + t * abs(v) for k, v in rims.items()}

    # both branches on a common z grid: top node, then the path's nodes down to the outlet
    def branch(p: PathFit, side: str):
        z = np.concatenate([[max(z_rim[side], p.z_m[0])], p.z_m])
        s = np.concatenate([[rims[side]], p.r_m])
        return z[::-1], s[::-1]

    zl, sl = branch(left, "left")
    zr, sr = branch(right, "right")
    zz = np.unique(np.concatenate([zl, zr]))
    width = np.interp(zz, zr, sr) - np.interp(zz, zl, sl)
    area = float(np.trapezoid(np.maximum(width, 0.0), zz))
    top = max(zl[-1], zr[-1])
    area += (rims["right"] - rims["left"]) * max(H - top, 0.0)
    return area * geometry.depth_m


@dataclass
class PlanarFCB:
    """``fraction`` chosen, ``left``/``right`` PathFits, ``dq`` (dQ/Q_exit), ``trials``
    [(f, dQ/Q_exit)]."""

    fraction: float
    left: PathFit
    right: PathFit
    dq: float
    trials: list


def planar_fcb_at_time(
    geometry,
    field: ResidenceField,
    z_nodes_m,
    *,
    q_exit: float,
    q_cone: float,
    dilation: float,
    fill_height_m: float,
    repose_deg: float,
    fractions=None,
    discharge=None,
) -> PlanarFCB:
    """The planar FCB at one time by the thesis's method (module docstring).

    Parameters
    ----------
    geometry : a planar geometry
    field : the residence-time field (:class:`~analysis.inverse.residence_field.ResidenceField`)
    z_nodes_m : the path's levels, descending [m]
    q_exit : the volume discharged by then [m^2 x depth]
    q_cone : the crater's volume then [m^2 x depth]
    dilation : psi [-]
    fill_height_m : the initial surface's height [m]
    repose_deg : the crater's angle [deg]
    fractions : the trial starts, as shares of the axis-to-wall distance on each side [-]
        (default: 0.1 to 0.9, seven of them; the volume balance's root is bracketed between two)
    discharge : a :class:`~analysis.models.discharge.Discharge` of varying rate, the
        path times then taken by Eq. (7.21); ``None``: a constant rate

    Returns
    -------
    PlanarFCB
        both branches' paths, the share of the axis-to-wall distance they start at and the
        volume balance's residual

    Raises
    ------
    InverseError
        when no start balances the volumes
    """
    fractions = np.linspace(0.1, 0.9, 7) if fractions is None else fractions
    h_c = float(Crater(geometry, repose_deg, fill_height_m).depth(q_cone))
    balance = _VolumeBalance(
        geometry,
        field,
        np.asarray(z_nodes_m, float),
        discharge,
        (q_exit, q_cone, dilation),
        (fill_height_m, h_c, repose_deg),
    )
    trials = []
    for f in fractions:
        try:
            trials.append((float(f), balance.solve(f)))
        except InverseError:
            continue
    if not trials:
        raise InverseError("planar FCB: no trial start gave a path")
    best = min(trials, key=lambda tr: abs(tr[1][2]))
    fs = [tr[0] for tr in trials]
    dqs = [tr[1][2] for tr in trials]
    for a, b, da, db in zip(fs[:-1], fs[1:], dqs[:-1], dqs[1:]):
        if da * db < 0:
            f = brentq(lambda x: balance.solve(x)[2], a, b, xtol=5e-3)
            left, right, dq = balance.solve(f)
            return PlanarFCB(f, left, right, dq, list(zip(fs, dqs)))
    f, (left, right, dq) = best
    return PlanarFCB(f, left, right, dq, list(zip(fs, dqs)))


class _VolumeBalance:
    """The volume balance of :func:`planar_fcb_at_time` as a function of the trial start
    ``f`` (a share of the axis-to-wall distance on each side): both branches' paths and the
    balance's residual ``1 - (q_cone + psi q_flow) / q_exit``, each ``f`` solved once
    (brentq's root is one of its evaluations). A continuation: each side's fit starts from
    the nearest trial's solution, its radii scaled to the new start (a few iterations instead
    of some fifty from the semi-infinite guess, and on the branch of solutions the first
    trial's multi-start chose)."""

    def __init__(self, geometry, field, z, discharge, volumes, surface):
        self.geometry, self.field, self.z, self.discharge = geometry, field, z, discharge
        self.q_exit, self.q_cone, self.dilation = volumes
        self.surface = surface  # (fill height [m], crater depth [m], repose angle [deg])
        self.solved: dict[float, tuple] = {}
        self.last: dict[str, tuple[float, np.ndarray]] = {}

    def start(self, side: str, f: float):
        if side not in self.last:
            return None
        f0, x = self.last[side]
        return np.concatenate([[x[0]], x[1:] * (f / f0)])

    def solve(self, f: float) -> tuple:
        if f in self.solved:
            return self.solved[f]
        paths = {}
        for side, wall in zip(("left", "right"), self.geometry.wall_offsets_m):
            x0 = self.start(side, f)
            # the first trial searches (multi-start); the others continue from its solution
            paths[side] = fit_path(
                self.geometry,
                self.field,
                f * wall,
                self.z,
                discharge=self.discharge,
                x0=x0,
                multi_start=x0 is None,
            )
            self.last[side] = (f, paths[side].result.x)
        left, right = paths["left"], paths["right"]
        q_flow = planar_flow_volume(self.geometry, left, right, *self.surface) - self.q_cone
        dq = 1 - (self.q_cone + self.dilation * q_flow) / self.q_exit
        self.solved[f] = (left, right, dq)
        return self.solved[f]
