"""The truth FCB at a sweep of thresholds (:mod:`silo_io.fcb_definitions`): shares of the axis
speed, absolute speeds, and displacement within a window, each by the headline definitions'
rule (:func:`dem.truth.boundary_by_threshold`). Numpy only, like :mod:`dem.truth`.
"""

from __future__ import annotations

import numpy as np

from silo_io.fcb_definitions import SWEEP

from .truth import (
    DISPLACED_FRACTION,
    Boundary,
    CellFields,
    CellGrid,
    boundary_by_threshold,
    speeds,
)


def cell_share(grid: CellGrid, x, z, mask) -> np.ndarray:
    """The share of each cell's particles for which ``mask`` holds (NaN in empty cells).

    Parameters
    ----------
    grid : the grid
    x, z : positions [m]
    mask : (N,) bool, one per particle

    Returns
    -------
    numpy.ndarray
        (nz, nx) [-]
    """
    idx, ok = grid.flat_index(np.asarray(x), np.asarray(z))
    n = grid.nx * grid.nz
    count = np.bincount(idx[ok], minlength=n)
    hit = np.bincount(idx[ok], weights=np.asarray(mask)[ok].astype(float), minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (hit / count).reshape(grid.nz, grid.nx)


class MovedWindows:
    """Which particles moved more than one diameter in the last ``W`` seconds, frame by frame,
    for the sweep's ``moved@W`` definitions (:mod:`silo_io.fcb_definitions`). It keeps each
    frame's positions for as long as the longest window needs them; while the discharge is
    younger than a window, the positions at opening stand in for the ones ``W`` ago.

    Parameters
    ----------
    x0_m, z0_m : (N,) every particle's position when the outlet opened [m]
    windows_s : the windows [s]
    """

    def __init__(self, x0_m: np.ndarray, z0_m: np.ndarray, windows_s):
        self.x0_m, self.z0_m = np.asarray(x0_m, float), np.asarray(z0_m, float)
        self.windows_s = tuple(float(w) for w in windows_s)
        self._history: list[tuple[float, np.ndarray, np.ndarray]] = []

    def share(self, grid: CellGrid, t_s: float, p, x, z, diameter_m: float) -> dict:
        """Record a frame and return each cell's share of particles moved in each window.

        Parameters
        ----------
        grid : the truth grid
        t_s : the frame's time since opening [s]
        p : (n,) the live particles' indices into the arrays at opening
        x, z : (n,) their positions [m]
        diameter_m : the particle diameter [m]

        Returns
        -------
        dict
            window [s] -> (nz, nx) share [-] (:func:`cell_share`)
        """
        xa = np.full(len(self.x0_m), np.nan)
        za = np.full(len(self.x0_m), np.nan)
        xa[p], za[p] = x, z
        hist = self._history
        hist.append((float(t_s), xa, za))
        eps = 1e-9
        longest = max(self.windows_s)
        while len(hist) > 1 and hist[1][0] <= t_s - longest + eps:
            hist.pop(0)  # the frame after it is old enough for every window
        out = {}
        for w in self.windows_s:
            past = [h for h in hist if h[0] <= t_s - w + eps]
            xt, zt = (past[-1][1][p], past[-1][2][p]) if past else (self.x0_m[p], self.z0_m[p])
            out[w] = cell_share(grid, x, z, np.hypot(x - xt, z - zt) > diameter_m)
        return out


def fcb_sweep(
    grid: CellGrid,
    fields: CellFields,
    axis_x: float,
    diameter_m: float,
    moved_share: dict[float, np.ndarray],
    mean_speed_m_s: float,
    definitions=SWEEP,
) -> dict[str, Boundary]:
    """The FCB per row at every threshold of the sweep (:mod:`silo_io.fcb_definitions`), by
    :func:`fcb_truth`'s rule.

    Parameters
    ----------
    grid : the grid
    fields : the coarse-grained fields
    axis_x : the outlet axis [m]
    diameter_m : the particle diameter [m]
    moved_share : window [s] -> (nz, nx) share of each cell's particles that moved more than
        one diameter in that window (:func:`cell_share`), for the ``moved`` definitions
    mean_speed_m_s : the silo's mean downward speed, the bulk rate over the plan area [m/s],
        for the ``mean_speed`` definitions (NaN: none yet, those boundaries are NaN)
    definitions : the definitions to compute

    Returns
    -------
    dict of str to Boundary
        definition name -> its boundary
    """
    occ, speed, centre_speed = speeds(grid, fields, axis_x)
    out = {}
    for defn in definitions:
        if defn.kind == "relative_speed":
            vals, thr = speed, defn.value * centre_speed
        elif defn.kind == "absolute_speed":
            vals, thr = speed, defn.value * diameter_m
        elif defn.kind == "mean_speed":
            thr = defn.value * mean_speed_m_s if np.isfinite(mean_speed_m_s) else np.inf
            vals = speed
        else:
            vals, thr = np.nan_to_num(moved_share[defn.value]), DISPLACED_FRACTION
        left, right = boundary_by_threshold(vals, thr, occ, grid.x_centres, axis_x, grid.width_m)
        out[defn.name] = Boundary(left, right)
    return out


def mean_downward_speed(
    t_s: np.ndarray,
    discharged_area_m2: np.ndarray,
    packing_fraction: float,
    width_m: float,
    span_s: float = 1.0,
) -> float:
    """The silo's mean downward speed at the last frame: the bulk rate over the last ``span_s``
    (the solid area discharged over the settled packing fraction, per unit depth) over the
    width [m/s]; NaN at the first frame.

    Parameters
    ----------
    t_s : the frames' times [s], the last one now
    discharged_area_m2 : the solid area discharged by each frame [m^2 per unit depth]
    packing_fraction : the settled bed's packing fraction [-]
    width_m : the silo's width [m]
    span_s : the span the rate is measured over [s]

    Returns
    -------
    float
        [m/s]
    """
    t = np.asarray(t_s, float)
    a = np.asarray(discharged_area_m2, float)
    if len(t) < 2 or t[-1] <= t[0] or not packing_fraction > 0:
        return float("nan")
    k = int(np.searchsorted(t, t[-1] - span_s - 1e-9, side="right")) - 1
    k = min(max(k, 0), len(t) - 2)
    rate = (a[-1] - a[k]) / (t[-1] - t[k]) / packing_fraction
    return float(rate / width_m)
