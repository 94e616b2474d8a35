"""Ground truth of a planar silo flow from particle arrays (numpy only, no pymunk).

Every function takes plain arrays in SI units (silo frame: ``x`` from the left wall, ``z`` up
from the floor), so the same code serves the live simulation and a log read back later.

Definitions (SPEC section 5)
----------------------------
Coarse graining
    A regular grid of square cells of side ``cell_m`` (default two mean diameters). A
    particle contributes its whole area to the cell holding its centre; the packing
    fraction is the particle area in a cell over the cell area; velocities are area-weighted
    means. Cells with packing fraction below :data:`OCCUPIED_FRACTION` are "empty" (above the
    surface, or in the free-fall arch).
Flow channel boundary, three definitions, one per row of cells
    ``displacement``: more than half of the particles in the cell have moved more than one
    mean diameter since the outlet opened; ``relative_speed``: speed above 1 % of the speed
    of the cell on the outlet centre line in the same row; ``absolute_speed``: speed above one
    mean diameter per second. From the outlet-axis cell the scan walks outwards on each side
    to the first cell that is not flowing; the boundary is the edge between the last flowing
    and the first non-flowing cell (the wall when the whole row flows), so its resolution is
    half a cell. A row whose axis cell is empty or not flowing has no boundary (NaN).
    The same rule at a sweep of thresholds (shares of the axis speed, absolute speeds,
    displacement within a window) is :mod:`dem.truth_sweep`.
Dilation
    ``psi = 1 - phi_flowing / phi_initial``, the thesis's (3.12) ``rho_flow = rho_b (1 - psi)``
    with packing fractions in place of densities: ``phi_initial`` is the mean packing fraction
    of the interior cells of the settled bed, ``phi_flowing`` that of the interior flowing
    cells (absolute-speed definition) at the frame.
Kinematic constant
    ``u = B dw/dx`` with ``w = -vz`` the downward speed (Nedderman and Tuzun, 1979). Per row,
    B is the least-squares slope through the origin of ``u`` on ``dw/dx`` over the flowing
    cells of the time-averaged velocity field: ``B = sum(u g) / sum(g^2)`` with ``g = dw/dx``.
Angle of repose
    Of each dead zone, from the final top-surface profile: the line from the outlet edge to
    the heap's height at the wall (headline), and a line fitted to the heap's surface
    (:func:`repose_angles`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from silo_io.summary import ReposeAngles

OCCUPIED_FRACTION = 0.25
RELATIVE_SPEED_FRACTION = 0.01
DISPLACED_FRACTION = 0.5


@dataclass(frozen=True)
class CellGrid:
    """Square cells covering ``0 <= x <= width_m``, ``0 <= z <= height_m``."""

    width_m: float
    height_m: float
    cell_m: float

    @property
    def nx(self) -> int:
        return max(1, int(round(self.width_m / self.cell_m)))

    @property
    def nz(self) -> int:
        return max(1, int(math.ceil(self.height_m / self.cell_x)))

    @property
    def cell_x(self) -> float:
        """Actual cell width [m] (the width is divided into whole cells)."""
        return self.width_m / self.nx

    @property
    def x_centres(self) -> np.ndarray:
        return (np.arange(self.nx) + 0.5) * self.cell_x

    @property
    def z_centres(self) -> np.ndarray:
        return (np.arange(self.nz) + 0.5) * self.cell_x

    def flat_index(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The flat cell index of each point.

        Parameters
        ----------
        x, z : positions [m]

        Returns
        -------
        index : numpy.ndarray of int
        inside : numpy.ndarray of bool
            the points inside the grid (their index is meaningless elsewhere)
        """
        j = np.floor(x / self.cell_x).astype(np.int64)
        i = np.floor(z / self.cell_x).astype(np.int64)
        ok = (i >= 0) & (i < self.nz) & (j >= 0) & (j < self.nx)
        return i * self.nx + j, ok


@dataclass(frozen=True)
class CellFields:
    """Coarse-grained fields on a :class:`CellGrid`, arrays of shape (nz, nx), row 0 at the
    floor (:func:`coarse_grain`).

    Attributes
    ----------
    vx, vz : area-weighted mean velocity [m/s] (NaN in empty cells)
    packing_fraction : particle area over cell area [-]
    displaced_fraction : share of the cell's particles displaced more than a diameter [-]
        (NaN in empty cells, or when no displacement was given)
    count : particles per cell [-]
    """

    vx: np.ndarray
    vz: np.ndarray
    packing_fraction: np.ndarray
    displaced_fraction: np.ndarray
    count: np.ndarray

    def grids(self) -> dict[str, np.ndarray]:
        """The fields by name, for the MCAP grid encoder (:data:`silo_io.mcap_contract.GRID_FIELDS`).

        Returns
        -------
        dict of str to numpy.ndarray
            (nz, nx) each, in its unit
        """
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class Boundary:
    """One FCB definition's boundary per grid row: ``left_m``, ``right_m`` [m] (NaN: none)."""

    left_m: np.ndarray
    right_m: np.ndarray


@dataclass(frozen=True)
class FcbTruth:
    """The truth FCB by its three definitions (module docstring), per grid row."""

    displacement: Boundary
    relative_speed: Boundary
    absolute_speed: Boundary

    def to_dict(self) -> dict[str, dict[str, np.ndarray]]:
        """The ``/truth/fcb`` message's layout.

        Returns
        -------
        dict
            definition -> ``{"left_m", "right_m"}`` per row [m]
        """
        return {f.name: dataclasses.asdict(getattr(self, f.name)) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class Dilation:
    """The flowing zone's packing at one frame (:func:`dilation`).

    Attributes
    ----------
    packing_fraction_initial : the settled bed's interior packing fraction [-]
    packing_fraction_flowing : the interior flowing cells' packing fraction [-] (NaN: fewer
        than three flowing cells)
    dilation : ``psi = 1 - phi_flowing / phi_initial`` [-], Eq. (3.12)
    flowing_cells : cells counted as flowing [-]
    """

    packing_fraction_initial: float
    packing_fraction_flowing: float
    dilation: float
    flowing_cells: int


@dataclass(frozen=True)
class KinematicProfile:
    """B(z) regressed per grid row (:func:`kinematic_constant`).

    Attributes
    ----------
    z_m : row centres [m]
    B_m : kinematic constant [m] (NaN where the row does not resolve it)
    stderr_m : its standard error [m]
    cells : cells used per row [-]
    """

    z_m: np.ndarray
    B_m: np.ndarray
    stderr_m: np.ndarray
    cells: np.ndarray


@dataclass(frozen=True)
class DischargeRate:
    """The steady discharge rate of :func:`discharge_rate`.

    Attributes
    ----------
    rate_per_s : particles per second [1/s] (NaN: fewer than ten exits, or all in one step)
    r2 : the linear fit's R^2 [-]
    t_lo_s, t_hi_s : the fitted interval of exit times [s]
    """

    rate_per_s: float
    r2: float
    t_lo_s: float
    t_hi_s: float


def coarse_grain(grid: CellGrid, x, z, vx, vz, radius, displaced=None) -> CellFields:
    """Coarse-grained fields on a grid: velocities area-weighted, packing fraction, the share of
    displaced particles per cell. Points outside the grid are ignored.

    Parameters
    ----------
    grid : the grid
    x, z : positions [m]
    vx, vz : velocities [m/s]
    radius : radii [m]
    displaced : a mask of the particles counted as displaced (None: none)

    Returns
    -------
    CellFields
    """
    idx, ok = grid.flat_index(np.asarray(x), np.asarray(z))
    idx = idx[ok]
    area = np.pi * np.asarray(radius)[ok] ** 2
    n = grid.nx * grid.nz
    a_sum = np.bincount(idx, weights=area, minlength=n)
    count = np.bincount(idx, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.bincount(idx, weights=area * np.asarray(vx)[ok], minlength=n) / a_sum
        w = np.bincount(idx, weights=area * np.asarray(vz)[ok], minlength=n) / a_sum
        if displaced is None:
            dfrac = np.full(n, np.nan)
        else:
            dfrac = (
                np.bincount(idx, weights=np.asarray(displaced)[ok].astype(float), minlength=n)
                / count
            )
    shape = (grid.nz, grid.nx)
    return CellFields(
        vx=u.reshape(shape),
        vz=w.reshape(shape),
        packing_fraction=(a_sum / grid.cell_x**2).reshape(shape),
        displaced_fraction=dfrac.reshape(shape),
        count=count.reshape(shape),
    )


def surface_profile(x, z, radius, width_m: float, bin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The top-surface height per column: the highest particle top.

    Parameters
    ----------
    x, z : positions [m]
    radius : radii [m]
    width_m : the silo's width [m]
    bin_m : the column width [m]

    Returns
    -------
    x_centres, height : numpy.ndarray
        [m]; height 0 where a column is empty
    """
    nb = max(1, int(round(width_m / bin_m)))
    edges_w = width_m / nb
    j = np.clip(np.floor(np.asarray(x) / edges_w).astype(np.int64), 0, nb - 1)
    top = np.zeros(nb)
    np.maximum.at(top, j, np.asarray(z) + np.asarray(radius))
    return (np.arange(nb) + 0.5) * edges_w, top


def boundary_by_threshold(
    values: np.ndarray,
    threshold: np.ndarray | float,
    occupied: np.ndarray,
    x_centres: np.ndarray,
    axis_x: float,
    width_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The left and right boundary per row of the region ``values > threshold`` that contains
    the outlet axis (see the module docstring for the rule).

    Parameters
    ----------
    values : (nz, nx) the field
    threshold : the threshold, a number or one per row
    occupied : (nz, nx) cells holding solid
    x_centres : the columns' centres [m]
    axis_x : the outlet axis [m]
    width_m : the silo's width [m]

    Returns
    -------
    left, right : numpy.ndarray
        x per row [m]
    """
    nz, nx = values.shape
    thr = np.broadcast_to(
        np.asarray(threshold, float).reshape(-1, 1)
        if np.ndim(threshold)
        else np.full((nz, 1), float(threshold)),
        (nz, 1),
    )
    flowing = occupied & (values > thr)
    j0 = int(np.argmin(np.abs(x_centres - axis_x)))  # the column on the outlet axis
    half = (x_centres[1] - x_centres[0]) / 2 if nx > 1 else width_m / 2
    left = np.full(nz, np.nan)
    right = np.full(nz, np.nan)
    for i in range(nz):
        if not flowing[i, j0]:
            continue
        j = j0
        while j > 0 and flowing[i, j - 1]:
            j -= 1
        left[i] = x_centres[j] - half if j > 0 else 0.0
        j = j0
        while j < nx - 1 and flowing[i, j + 1]:
            j += 1
        right[i] = x_centres[j] + half if j < nx - 1 else width_m
    return left, right


def speeds(grid: CellGrid, fields: CellFields, axis_x: float):
    """What the speed definitions of the FCB read: the occupied cells, each cell's speed, and
    each row's speed on the outlet axis (inf where that cell is empty: no boundary there).

    Parameters
    ----------
    grid : the grid
    fields : the coarse-grained fields
    axis_x : the outlet axis [m]

    Returns
    -------
    occupied : (nz, nx) bool
    speed : (nz, nx) [m/s]
    axis_speed : (nz, 1) [m/s]
    """
    occ = fields.packing_fraction >= OCCUPIED_FRACTION
    speed = np.hypot(np.nan_to_num(fields.vx), np.nan_to_num(fields.vz))
    j0 = int(np.argmin(np.abs(grid.x_centres - axis_x)))
    return occ, speed, np.where(occ[:, j0], speed[:, j0], np.inf)


def fcb_truth(grid: CellGrid, fields: CellFields, axis_x: float, diameter_m: float) -> FcbTruth:
    """The FCB by the three definitions, per row (the absolute-speed threshold is one diameter per
    second).

    Parameters
    ----------
    grid : the grid
    fields : the coarse-grained fields
    axis_x : the outlet axis [m]
    diameter_m : the particle diameter [m]

    Returns
    -------
    FcbTruth
    """
    occ, speed, centre_speed = speeds(grid, fields, axis_x)
    out = {}
    for name, vals, thr in (
        ("displacement", np.nan_to_num(fields.displaced_fraction), DISPLACED_FRACTION),
        ("relative_speed", speed, RELATIVE_SPEED_FRACTION * centre_speed),
        ("absolute_speed", speed, diameter_m / 1.0),
    ):
        left, right = boundary_by_threshold(vals, thr, occ, grid.x_centres, axis_x, grid.width_m)
        out[name] = Boundary(left, right)
    return FcbTruth(**out)


def interior_mask(fields: CellFields) -> np.ndarray:
    """Cells that are full and whose four neighbours are full (away from surface and walls).

    Parameters
    ----------
    fields : the coarse-grained fields

    Returns
    -------
    numpy.ndarray of bool
    """
    occ = fields.packing_fraction >= OCCUPIED_FRACTION
    inner = occ.copy()
    inner[0, :] = inner[-1, :] = False
    inner[:, 0] = inner[:, -1] = False
    inner[1:-1, 1:-1] &= occ[:-2, 1:-1] & occ[2:, 1:-1] & occ[1:-1, :-2] & occ[1:-1, 2:]
    return inner


def initial_packing_fraction(fields: CellFields) -> float:
    """The mean packing fraction of the interior cells of the settled bed.

    Parameters
    ----------
    fields : the settled bed's fields

    Returns
    -------
    float
        [-]
    """
    m = interior_mask(fields)
    # the floor row is excluded too (wall ordering); interior_mask drops row 0 already
    return float(np.mean(fields.packing_fraction[m])) if m.any() else float("nan")


def dilation(fields: CellFields, phi_initial: float, diameter_m: float) -> Dilation:
    """The packing fraction of the flowing zone and the dilation ``psi`` at one frame.

    Parameters
    ----------
    fields : the frame's fields
    phi_initial : the settled bed's packing fraction [-]
    diameter_m : the particle diameter [m] (the flowing threshold's speed scale)

    Returns
    -------
    Dilation
    """
    inner = interior_mask(fields)
    speed = np.hypot(np.nan_to_num(fields.vx), np.nan_to_num(fields.vz))
    flowing = inner & (speed > diameter_m / 1.0)
    phi = fields.packing_fraction
    phi_flow = float(np.mean(phi[flowing])) if flowing.sum() >= 3 else float("nan")
    return Dilation(
        packing_fraction_initial=phi_initial,
        packing_fraction_flowing=phi_flow,
        dilation=1 - phi_flow / phi_initial if np.isfinite(phi_flow) else float("nan"),
        flowing_cells=int(flowing.sum()),
    )


def kinematic_constant(
    grid: CellGrid,
    vx: np.ndarray,
    vz: np.ndarray,
    packing: np.ndarray,
    diameter_m: float,
    min_cells: int = 4,
) -> KinematicProfile:
    """B(z) from a (time-averaged) velocity field, by regressing ``u`` on ``dw/dx`` per row.

    Parameters
    ----------
    grid : the grid
    vx, vz : (nz, nx) velocities [m/s]
    packing : (nz, nx) packing fraction [-]
    diameter_m : the particle diameter [m] (the flowing threshold's speed scale)
    min_cells : the fewest flowing cells with flowing neighbours a row's regression needs

    Returns
    -------
    KinematicProfile
        NaN where a row has too few cells
    """
    w = -np.nan_to_num(vz)
    u = np.nan_to_num(vx)
    g = np.gradient(w, grid.cell_x, axis=1)
    occ = packing >= OCCUPIED_FRACTION
    speed = np.hypot(u, w)
    flow = occ & (speed > diameter_m / 1.0)
    use = flow.copy()
    use[:, 0] = use[:, -1] = False
    use[:, 1:-1] &= flow[:, :-2] & flow[:, 2:]
    nz = grid.nz
    B = np.full(nz, np.nan)
    se = np.full(nz, np.nan)
    n = use.sum(axis=1)
    for i in range(nz):
        if n[i] < min_cells:
            continue
        gi, ui = g[i, use[i]], u[i, use[i]]
        den = float(np.sum(gi * gi))
        if den <= 0:
            continue
        B[i] = float(np.sum(ui * gi)) / den
        resid = ui - B[i] * gi
        se[i] = math.sqrt(float(np.sum(resid**2)) / max(n[i] - 1, 1) / den)
    return KinematicProfile(z_m=grid.z_centres, B_m=B, stderr_m=se, cells=n)


def repose_angles(
    x_surface: np.ndarray,
    z_surface: np.ndarray,
    outlet_left_m: float,
    outlet_right_m: float,
    width_m: float,
    diameter_m: float,
) -> ReposeAngles:
    """The angle of repose of each dead zone from the final surface profile.

    Two measures per side:

    ``<side>_deg`` (the headline)
        toe to wall: the line from the outlet edge on the floor to the heap's height at the
        wall, ``atan(h_w / (L - 3.5 d))``, with ``h_w`` the mean surface height between two
        and five diameters from the wall (clear of the single columns of particles that
        friction and rolling resistance can stand against a wall) and ``L`` the floor length
        from the wall to the outlet edge. This is the thesis's dead zone (a triangle at the
        angle of repose from the outlet edge to the wall, §3.9 and §5.2) and is not thrown by
        cliffs or plateaus on the heap.
    ``<side>_fit_deg``
        slope of a straight line fitted (scipy.stats.linregress) to the surface between one
        diameter beyond the outlet edge and two diameters from the wall, with its ``r2``.

    A side whose heap is lower than 1.5 diameters at the wall (no dead zone, e.g. a hopper or
    the wall side of a fully eccentric outlet) gets NaN. ``mean_deg`` averages the sides.

    Parameters
    ----------
    x_surface, z_surface : the final surface profile [m]
    outlet_left_m, outlet_right_m : the outlet's edges [m]
    width_m : the silo's width [m]
    diameter_m : the particle diameter [m]

    Returns
    -------
    ReposeAngles
        [deg]
    """
    d = diameter_m
    out = {}
    sides = (
        (
            "left",
            outlet_left_m,
            (x_surface > 2 * d) & (x_surface < 5 * d),
            (x_surface < outlet_left_m - d) & (x_surface > 2 * d),
        ),
        (
            "right",
            width_m - outlet_right_m,
            (x_surface > width_m - 5 * d) & (x_surface < width_m - 2 * d),
            (x_surface > outlet_right_m + d) & (x_surface < width_m - 2 * d),
        ),
    )
    angles = []
    for name, run, at_wall, slope in sides:
        h_wall = float(np.mean(z_surface[at_wall])) if at_wall.any() else 0.0
        ok = run > 6 * d and h_wall >= 1.5 * d
        out[f"{name}_deg"] = (
            math.degrees(math.atan(h_wall / (run - 3.5 * d))) if ok else float("nan")
        )
        if ok:
            angles.append(out[f"{name}_deg"])
        m = slope & (z_surface > 1.5 * d)
        if ok and m.sum() >= 4:
            fit = stats.linregress(x_surface[m], z_surface[m])
            out[f"{name}_fit_deg"] = math.degrees(math.atan(abs(fit.slope)))
            out[f"{name}_fit_r2"] = float(fit.rvalue**2)
        else:
            out[f"{name}_fit_deg"] = out[f"{name}_fit_r2"] = float("nan")
    out["mean_deg"] = float(np.mean(angles)) if angles else float("nan")
    return ReposeAngles(**out)


def discharge_rate(exit_times_s: np.ndarray, lo: float = 0.1, hi: float = 0.9) -> DischargeRate:
    """The steady discharge rate from exit times: a linear fit of the exit count against time
    over the exits between fractions ``lo`` and ``hi`` of all exits (the middle 80 % by
    default).

    Parameters
    ----------
    exit_times_s : the exit times [s]
    lo, hi : the shares of the exits fitted [-]

    Returns
    -------
    DischargeRate
    """
    t = np.sort(np.asarray(exit_times_s, float))
    n = len(t)
    nan = float("nan")
    if n < 10:
        return DischargeRate(nan, nan, nan, nan)
    a, b = int(lo * n), int(hi * n)
    if t[b - 1] <= t[a]:  # every exit in one step (a broken bed, not a discharge): no rate
        return DischargeRate(nan, nan, float(t[a]), float(t[b - 1]))
    fit = stats.linregress(t[a:b], np.arange(a, b) + 1)
    return DischargeRate(float(fit.slope), float(fit.rvalue**2), float(t[a]), float(t[b - 1]))
