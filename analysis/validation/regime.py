"""The flow regime of a run, measured from its ground truth, and the thesis's regime targets.

A testbed can only say how far the thesis's inferences hold if its silo flows the way the
thesis's did: internal funnel flow, a fully developed flow channel boundary (FCB) well inside
the wall, stagnant solid between it and the wall (Zhang 1997, §3.5-3.6, Table 3.6). This module
measures, from one run's log (:class:`silo_io.run_log.RunLog`, read with fields), every
number that decides the regime, and compares them with the thesis's.

**Definitions** (all over the fully developed window, 20-60 % of the final exits,
:data:`analysis.validation.truth_extract.WINDOW`):

Standard heights
    The thesis's marker levels 1-5 scaled to the run's fill height, ``z = (100..500 mm) x
    H_fill / 870 mm`` (§3.2.3): exactly 100-500 mm in the model silo.
FCB half-width
    Per truth definition (:mod:`dem.truth`) the mean of the left and right distances from
    the outlet axis (:func:`analysis.validation.truth_extract.fcb_truth_at_levels`); ``reaches_wall``
    when either side is within one cell of the nearest wall at that height (a hopper wall
    where there is one, :func:`wall_distances`).
Speed ratios
    From the time-averaged downward speed ``w(x)`` of the field row at the height:
    ``axis_over_mean`` = ``w`` on the axis over the mean of ``w`` over the occupied cells of
    the row; ``wall_over_axis`` = mean ``w`` of the cells 1-3 diameters from the nearer wall
    over ``w`` on the axis (0: stagnant wall, 1: plug flow).
Effective B
    The kinematic model's point-sink solution is a Gaussian in ``x`` of variance
    ``sigma^2 = 2 B z`` (Nedderman and Tuzun 1979; the planar form of Eq. (5.5)). ``sigma``
    comes from a least-squares Gaussian fit (``scipy.optimize.curve_fit``) to ``w(x)`` of the
    row; ``B_eff = sigma^2 / (2 z)`` [m] with ``z`` from the floor. The converging zone is
    the rows whose relative-speed FCB stays off both walls; ``B_eff_converging_m`` is the
    median there, and ``B_profile_m`` the profile B(z) over those rows, summarised by the
    straight line ``B(z) = B0 (1 + g z)`` (:meth:`Regime.B_linear`, least squares): the form
    of the Bayesian inversion's B(z) (:mod:`analysis.models.posterior`), so that a run's B(z)
    reads beside the posterior on the thesis's data.
Stagnant fraction
    The share of the occupied cells below the surface whose mean speed is below 1 % of the
    axis speed of their row (the relative-speed definition): the solid that does not take
    part in the flow.
Discharge
    The steady bulk rate [m^2/s per unit depth] from the summary (the solid rate over the
    settled packing fraction) and its steadiness, the coefficient of variation of the rate
    over 1 s intervals between 10 % and 90 % of the exits.
Dead zone
    The summary's toe-to-wall angle (:func:`dem.truth.repose_angles`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import curve_fit

from analysis.validation.truth_extract import (
    fcb_sweep_at_levels,
    fcb_truth_at_levels,
    window_frames,
)
from silo_io.run_log import RunLog

#: The thesis's model-silo marker levels 1-5 [m] (§3.2.3) and its fill height [m].
THESIS_LEVELS_M = (0.1, 0.2, 0.3, 0.4, 0.5)
THESIS_FILL_M = 0.87
#: Table 3.6: equivalent radius of the fully developed FCB of the model silo, concentric
#: discharge [m], at THESIS_LEVELS_M, in a 325 mm radius.
THESIS_FCB_RADIUS_M = (0.0882, 0.1412, 0.1676, 0.1765, 0.1794)
THESIS_SILO_RADIUS_M = 0.325
#: B = 6.6 mm, "2 times the mean particle size" of the polypropylene pellets (§6.3).
THESIS_B_OVER_D = 2.0
#: Angle of repose of the pellets [deg] (§3.3.3).
THESIS_REPOSE_DEG = 34.0
#: Volumetric rates of the model silo: fully eccentric 5.32e-4, concentric 4.97e-4 m^3/s
#: (§3.10, remark 2: "5 % higher"; §3.6 gives 5.3e-4).
THESIS_RATE_RATIO_ECC_CONC = 5.32 / 4.97
#: The kinematic constant the thesis fitted to its model silo [m] (§6.3), constant in height.
THESIS_B_M = 0.0066
#: The thesis's regime number by the scorecard's definition (1 % of the axis speed at the
#: middle standard height, 300 mm: :attr:`Regime.regime_number`) through its fitted field:
#: 0.59 / 0.61 / 0.67 for B = 6.6 / 7.03 / 8.4 mm; the project's fit, 7.03 mm
#: (:func:`analysis.thesis.regime.thesis_regime_numbers`).
THESIS_REGIME_NUMBER = 0.61


@dataclass(frozen=True)
class Regime:
    """The flow regime of one run (module docstring for each definition).

    Attributes
    ----------
    name : scenario name and seed
    diameter_m : mean particle diameter [m]
    fill_height_m : settled fill height [m]
    axis_m : outlet axis x [m]; ``wall_distance_m`` : (left, right) axis-to-wall [m]
    z_m : (n,) standard heights [m]
    fcb_halfwidth_m : {definition: (n,)} FCB half-width [m]
    reaches_wall : {definition: (n,) bool}
    axis_over_mean, wall_over_axis : (n,) speed ratios [-]
    B_eff_m : (n,) effective kinematic constant at the heights [m]
    B_eff_converging_m : median effective B over the converging zone [m]
    B_profile_z_m, B_profile_m : (k,) heights [m] and effective B [m] of the converging zone's
        rows (:meth:`B_linear` fits a line to them)
    stagnant_fraction : [-]
    rate_m2_per_s : steady bulk discharge rate per unit depth [m^2/s]
    rate_cov : coefficient of variation of the rate over 1 s intervals [-]
    repose_deg : dead-zone angle [deg]
    jammed : the flow stopped with solid standing over the outlet (:func:`jammed`)
    discharged_fraction : share of the particles that left [-]
    profile_z_m, fcb_profile_m : (nz,) field-row heights and {definition: (nz,)} FCB
        half-width per row [m] (the regime figure)
    profile_x_m, profile_w_m_per_s : (nx,), (n, nx) the mean downward-speed rows, x from the
        axis [m]
    """

    name: str
    diameter_m: float
    fill_height_m: float
    axis_m: float
    wall_distance_m: tuple[float, float]
    z_m: np.ndarray
    fcb_halfwidth_m: dict
    reaches_wall: dict
    axis_over_mean: np.ndarray
    wall_over_axis: np.ndarray
    B_eff_m: np.ndarray
    B_eff_converging_m: float
    stagnant_fraction: float
    rate_m2_per_s: float
    rate_cov: float
    repose_deg: float
    #: (n,) axis-to-wall distance at the heights, mean of both sides [m]: the vertical walls'
    #: half width, or less where a hopper wall is nearer
    local_half_width_m: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    jammed: bool = False
    discharged_fraction: float = float("nan")
    profile_z_m: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    fcb_profile_m: dict = field(repr=False, default_factory=dict)
    profile_x_m: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    profile_w_m_per_s: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    B_profile_z_m: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    B_profile_m: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))

    def B_linear(self) -> tuple[float, float]:
        """The least-squares line ``B(z) = B0 (1 + g z)`` through the converging zone's B profile.

        Returns
        -------
        B0_m : float
            [m]
        g : float
            [1/m]; both NaN with fewer than three rows
        """
        z, B = np.asarray(self.B_profile_z_m, float), np.asarray(self.B_profile_m, float)
        ok = np.isfinite(z) & np.isfinite(B)
        if ok.sum() < 3:
            return float("nan"), float("nan")
        slope, B0 = np.polyfit(z[ok], B[ok], 1)
        return float(B0), float(slope / B0) if B0 != 0 else float("nan")

    @property
    def half_width_m(self) -> float:
        """Mean axis-to-wall distance [m]."""
        return float(np.mean(self.wall_distance_m))

    def channel_fraction(self, definition: str = "relative_speed") -> np.ndarray:
        """FCB half-width over the axis-to-wall distance at the heights (a hopper wall's, where it is
        nearer than the vertical walls).

        Parameters
        ----------
        definition : the truth definition (:data:`silo_io.mcap_contract.FCB_DEFINITIONS`)

        Returns
        -------
        numpy.ndarray
            [-] at each of :attr:`z_m`
        """
        local = (
            self.local_half_width_m
            if len(self.local_half_width_m) == len(self.z_m)
            else self.half_width_m
        )
        return self.fcb_halfwidth_m[definition] / local

    @property
    def regime_number(self) -> float:
        """Channel width over silo width at the middle standard height (300 of 870 mm, 0.345 of
        the fill), by the 1 %-speed definition: 1 for a channel that fills the silo [-]. The
        thesis's own fitted field gives 0.59-0.67 by the same definition
        (:func:`analysis.thesis.regime.thesis_regime_numbers`)."""
        return self.regime_number_by()

    def regime_number_by(self, definition: str = "relative_speed") -> float:
        """:attr:`regime_number` by another truth definition.

        Parameters
        ----------
        definition : a headline definition or a sweep name (:mod:`silo_io.fcb_definitions`)

        Returns
        -------
        float
            [-]; NaN where the log has no such definition
        """
        if definition not in self.fcb_halfwidth_m:
            return float("nan")
        return float(self.channel_fraction(definition)[len(self.z_m) // 2])

    def to_dict(self) -> dict[str, Any]:
        """The regime as JSON (a calibration run's cached ``regime.json``, the scorecard's ``regime``).

        Returns
        -------
        dict
            every field (arrays as lists) and the derived ``B_eff_over_d`` and ``regime_number``
        """
        return {
            "name": self.name,
            "diameter_m": self.diameter_m,
            "fill_height_m": self.fill_height_m,
            "z_m": self.z_m.tolist(),
            "half_width_m": self.half_width_m,
            "local_half_width_m": np.asarray(self.local_half_width_m).tolist(),
            "fcb_halfwidth_m": {k: v.tolist() for k, v in self.fcb_halfwidth_m.items()},
            "reaches_wall": {k: v.tolist() for k, v in self.reaches_wall.items()},
            "axis_over_mean": self.axis_over_mean.tolist(),
            "wall_over_axis": self.wall_over_axis.tolist(),
            "B_eff_m": self.B_eff_m.tolist(),
            "B_eff_converging_m": self.B_eff_converging_m,
            "B_eff_over_d": self.B_eff_converging_m / self.diameter_m,
            "stagnant_fraction": self.stagnant_fraction,
            "rate_m2_per_s": self.rate_m2_per_s,
            "rate_cov": self.rate_cov,
            "repose_deg": self.repose_deg,
            "regime_number": self.regime_number,
            "jammed": self.jammed,
            "discharged_fraction": self.discharged_fraction,
            "profile_z_m": self.profile_z_m.tolist(),
            "fcb_profile_m": {k: v.tolist() for k, v in self.fcb_profile_m.items()},
            "B_profile_z_m": np.asarray(self.B_profile_z_m).tolist(),
            "B_profile_m": np.asarray(self.B_profile_m).tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict) -> Regime:
        """Inverse of :meth:`to_dict` (the cached ``regime.json`` of a calibration run).

        Parameters
        ----------
        d : :meth:`to_dict`'s record (null for NaN)

        Returns
        -------
        Regime
            without the axis position (NaN) and with equal wall distances (the record's half width)
        """
        arr = lambda v: np.array([np.nan if x is None else x for x in v], float)  # noqa: E731
        hw = float(d["half_width_m"])
        return cls(
            name=d["name"],
            diameter_m=d["diameter_m"],
            fill_height_m=d["fill_height_m"],
            axis_m=float("nan"),
            wall_distance_m=(hw, hw),
            z_m=arr(d["z_m"]),
            fcb_halfwidth_m={k: arr(v) for k, v in d["fcb_halfwidth_m"].items()},
            reaches_wall={k: np.array(v, bool) for k, v in d["reaches_wall"].items()},
            local_half_width_m=arr(d.get("local_half_width_m", [])),
            axis_over_mean=arr(d["axis_over_mean"]),
            wall_over_axis=arr(d["wall_over_axis"]),
            B_eff_m=arr(d["B_eff_m"]),
            B_eff_converging_m=_num(d["B_eff_converging_m"]),
            stagnant_fraction=_num(d["stagnant_fraction"]),
            rate_m2_per_s=_num(d["rate_m2_per_s"]),
            rate_cov=_num(d["rate_cov"]),
            repose_deg=_num(d["repose_deg"]),
            jammed=bool(d["jammed"]),
            discharged_fraction=_num(d["discharged_fraction"]),
            profile_z_m=arr(d["profile_z_m"]),
            fcb_profile_m={k: arr(v) for k, v in d["fcb_profile_m"].items()},
            # cached before the profile was measured: empty
            B_profile_z_m=arr(d.get("B_profile_z_m", [])),
            B_profile_m=arr(d.get("B_profile_m", [])),
        )


def _num(v) -> float:
    return float("nan") if v is None else float(v)


def wall_distances(segments_m, axis_m: float, width_m: float, z_m) -> np.ndarray:
    """The distance from the axis to the nearest wall on each side at each height, from the
    silo's wall segments (vertical walls and any hopper walls).

    Parameters
    ----------
    segments_m : the wall segments ``((x0, z0), (x1, z1))`` [m]
    axis_m : the outlet axis's x [m]
    width_m : the silo's width [m]
    z_m : heights [m]

    Returns
    -------
    numpy.ndarray
        (n, 2) left and right distances [m]
    """
    out = np.empty((len(z_m), 2))
    for k, z in enumerate(np.asarray(z_m, float)):
        left, right = 0.0, width_m
        for (x0, z0), (x1, z1) in segments_m:
            if abs(z1 - z0) < 1e-12 or not min(z0, z1) <= z <= max(z0, z1):
                continue  # floors, or not at this height
            x = x0 + (x1 - x0) * (z - z0) / (z1 - z0)
            if x <= axis_m:
                left = max(left, x)
            else:
                right = min(right, x)
        out[k] = axis_m - left, right - axis_m
    return out


def jammed(log: RunLog, diameter_m: float) -> bool:
    """Whether the discharge stopped before its time limit with solid standing more than two
    diameters deep over the central half of the outlet (an arch), read from the last surface
    profile (the heaps' toes at the outlet edges do not count).

    Parameters
    ----------
    log : the run's log
    diameter_m : the particle diameter [m]

    Returns
    -------
    bool
    """
    if not log.surface or not log.summary:
        return False
    g = log.geometry
    limit = log.resolved_scenario.discharge.time_limit_s
    if log.summary.simulated_time_s >= limit - 1e-9:
        return False  # still flowing when the run was stopped
    if log.resolved_scenario.discharge.feeder is not None:
        return False  # a feeder decides when solid leaves
    x = np.asarray(log.surface[-1]["x_m"], float)
    z = np.asarray(log.surface[-1]["z_m"], float)
    centre, half = float(g["outlet_centre_m"]), float(g["outlet_width_m"]) / 4
    over = np.abs(x - centre) < half
    return bool(over.any() and np.max(z[over]) > 2 * diameter_m)


def standard_heights(fill_height_m: float) -> np.ndarray:
    """The thesis's levels 1-5 scaled to a fill height (§3.2.3).

    Parameters
    ----------
    fill_height_m : the fill height [m]

    Returns
    -------
    numpy.ndarray
        [m]
    """
    return np.asarray(THESIS_LEVELS_M) * fill_height_m / THESIS_FILL_M


def _gaussian(x, w0, x0, sigma):
    return w0 * np.exp(-0.5 * ((x - x0) / sigma) ** 2)


def gaussian_sigma(x_m: np.ndarray, w: np.ndarray) -> float:
    """The standard deviation of a Gaussian fitted to a speed profile.

    Parameters
    ----------
    x_m : offsets [m]
    w : the downward speed at each [m/s]

    Returns
    -------
    float
        [m]; NaN when the fit fails or the profile has no peak
    """
    ok = np.isfinite(w)
    x, w = x_m[ok], w[ok]
    if len(x) < 4 or not np.any(w > 0):
        return float("nan")
    i = int(np.argmax(w))
    pos = np.clip(w, 0, None)
    s0 = math.sqrt(max(float(np.sum(pos * (x - x[i]) ** 2) / np.sum(pos)), (x[1] - x[0]) ** 2))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            p, _ = curve_fit(_gaussian, x, w, p0=(w[i], x[i], s0), maxfev=4000)
    except (RuntimeError, ValueError):
        return float("nan")
    return abs(float(p[2]))


def _mean_field(log: RunLog, frames: np.ndarray) -> dict[str, np.ndarray]:
    """Packing-weighted time average of the velocity field over ``frames``."""
    sel = [log.fields[i] for i in frames if i < len(log.fields)]
    if not sel:
        raise ValueError(
            "run log: no /truth/fields frames in the window (read it with fields=True)"
        )
    phi = np.array([f["packing_fraction"] for f in sel])
    with np.errstate(invalid="ignore", divide="ignore"):
        wsum = phi.sum(0)
        vx = np.nansum([f["vx"] * f["packing_fraction"] for f in sel], axis=0) / wsum
        vz = np.nansum([f["vz"] * f["packing_fraction"] for f in sel], axis=0) / wsum
    return {"vx": vx, "vz": vz, "packing_fraction": phi.mean(0), "cell_m": float(sel[0]["cell_m"])}


def _rate_cov(log: RunLog) -> float:
    """CoV of the exit rate over 1 s intervals between 10 % and 90 % of the exits [-]."""
    t = np.sort(np.asarray(log.exits.get("t_s", []), float))
    if len(t) < 50:
        return float("nan")
    lo, hi = t[int(0.1 * len(t))], t[int(0.9 * len(t)) - 1]
    edges = np.arange(lo, hi, 1.0)
    if len(edges) < 3:
        return float("nan")
    counts = np.histogram(t, edges)[0].astype(float)
    return float(counts.std(ddof=1) / counts.mean()) if counts.mean() > 0 else float("nan")


def _speed_ratios(w, occ, xc, rows, z, axis, width, d, cell):
    """Per standard height: axis/mean and wall/axis downward speed, and the effective B of
    the speed profile's Gaussian width (NaN where the axis cell is empty or at rest)."""
    a_m, w_a, B = (np.full(len(z), np.nan) for _ in range(3))
    near_wall = (
        ((xc > d) & (xc < 3 * d + cell))
        if axis > width / 2
        else ((xc < width - d) & (xc > width - 3 * d - cell))
    )
    j0 = int(np.argmin(abs(xc - axis)))
    for k, i in enumerate(rows):
        row_occ = occ[i]
        if not row_occ[j0] or w[i, j0] <= 0:
            continue
        a_m[k] = w[i, j0] / np.mean(w[i, row_occ])
        w_a[k] = (
            np.mean(w[i, near_wall & row_occ]) / w[i, j0] if np.any(near_wall & row_occ) else np.nan
        )
        B[k] = gaussian_sigma(xc[row_occ] - axis, w[i, row_occ]) ** 2 / (2 * z[k])
    return a_m, w_a, B


def _converging_B(w, occ, xc, zr, conv, axis, width, d, fill, cell):
    """Heights [m] and effective B [m] of every grid row in the converging zone: rows whose
    relative-speed FCB ``conv`` (per frame average) stays off both walls, above 2 d and below
    0.8 H."""
    j0 = int(np.argmin(abs(xc - axis)))
    off = (np.abs(conv["left"]) < axis - cell) & (np.abs(conv["right"]) < width - axis - cell)
    zs, Bc = [], []
    for i in np.nonzero(off & (zr > 2 * d) & (zr < 0.8 * fill))[0]:
        if occ[i, j0] and w[i, j0] > 0:
            B = gaussian_sigma(xc[occ[i]] - axis, w[i, occ[i]]) ** 2 / (2 * zr[i])
            if np.isfinite(B):
                zs.append(zr[i])
                Bc.append(B)
    return np.array(zs, float), np.array(Bc, float)


def _half_widths(fcb: dict, dist: np.ndarray, cell: float) -> tuple[dict, dict]:
    """Per truth definition, the FCB's mean half width at each height [m] and whether either
    side reaches its wall (within a cell)."""
    half, walls = {}, {}
    for name, sides in fcb.items():
        left, right = np.abs(sides["left"]), np.abs(sides["right"])
        half[name] = (left + right) / 2
        walls[name] = (left >= dist[:, 0] - cell) | (right >= dist[:, 1] - cell)
    return half, walls


def _stagnant_fraction(speed, occ, zr, fill: float, j0: int) -> float:
    """The share of the occupied cells below the surface (0.9 of the fill) slower than 1 % of
    the axis speed at their row (NaN if there are none)."""
    below = occ & (zr[:, None] < 0.9 * fill)
    axis_speed = np.where(occ[:, j0], speed[:, j0], np.inf)[:, None]
    stagnant = below & (speed < 0.01 * axis_speed)
    return float(stagnant.sum() / below.sum()) if below.any() else float("nan")


def measure_regime(log: RunLog, heights_m=None) -> Regime:
    """The regime of one run (module docstring).

    Parameters
    ----------
    log : the run's log, read with ``fields=True``
    heights_m : the heights to measure at [m] (default: :func:`standard_heights`)

    Returns
    -------
    Regime
    """
    scen = log.scenario
    d = float(scen["material"]["diameter_m"])
    g = log.geometry
    axis, width = float(g["outlet_centre_m"]), float(g["width_m"])
    summ = log.summary
    fill = float(
        (summ.fill_height_m if summ else None) or scen["filling"].get("fill_height_m") or 0.0
    )
    z = standard_heights(fill) if heights_m is None else np.asarray(heights_m, float)
    frames = window_frames(log)
    mf = _mean_field(log, frames)
    cell = mf["cell_m"]
    nz, nx = mf["vz"].shape
    xc = (np.arange(nx) + 0.5) * cell
    w = -np.nan_to_num(mf["vz"])
    occ = mf["packing_fraction"] >= 0.25
    j0 = int(np.argmin(abs(xc - axis)))

    fcb = {**fcb_truth_at_levels(log, z, frames), **fcb_sweep_at_levels(log, z, frames)}
    dist = wall_distances(g.get("segments_m", []), axis, width, z)
    half, walls = _half_widths(fcb, dist, cell)

    rows = np.clip((z / cell).astype(int), 0, nz - 1)
    a_m, w_a, B = _speed_ratios(w, occ, xc, rows, z, axis, width, d, cell)

    zr = (np.arange(nz) + 0.5) * cell
    # every row: the figure and B's zone
    rows_fcb = {**fcb_truth_at_levels(log, zr, frames), **fcb_sweep_at_levels(log, zr, frames)}
    zc, Bc = _converging_B(w, occ, xc, zr, rows_fcb["relative_speed"], axis, width, d, fill, cell)

    stagnant = _stagnant_fraction(np.hypot(np.nan_to_num(mf["vx"]), w), occ, zr, fill, j0)

    prof = {k: (np.abs(v["left"]) + np.abs(v["right"])) / 2 for k, v in rows_fcb.items()}
    phi0 = (summ.packing_fraction_initial if summ else None) or 0.85
    return Regime(
        name=f"{scen.get('name', '?')}-seed{log.seed}",
        diameter_m=d,
        fill_height_m=fill,
        axis_m=axis,
        wall_distance_m=(axis, width - axis),
        z_m=z,
        fcb_halfwidth_m=half,
        reaches_wall=walls,
        local_half_width_m=dist.mean(axis=1),
        axis_over_mean=a_m,
        wall_over_axis=w_a,
        B_eff_m=B,
        B_eff_converging_m=float(np.median(Bc)) if len(Bc) else float("nan"),
        stagnant_fraction=stagnant,
        rate_m2_per_s=(summ.discharge_rate_m2_per_s if summ else float("nan")) / phi0,
        rate_cov=_rate_cov(log),
        repose_deg=summ.angle_of_repose_deg if summ else float("nan"),  # NaN: no heap
        jammed=jammed(log, d),
        discharged_fraction=summ.particles_discharged / summ.particles_filled
        if summ and summ.particles_filled
        else float("nan"),
        profile_z_m=zr,
        fcb_profile_m=prof,
        profile_x_m=xc - axis,
        profile_w_m_per_s=w[rows],
        B_profile_z_m=zc,
        B_profile_m=Bc,
    )
