"""The thesis's silo on the testbed's regime map, through its own fitted kinematic field.

The testbed's truth definitions (:mod:`silo_io.fcb_definitions`) are contours of a speed
field. The thesis's model silo has no measured field, but it has a fitted one: the kinematic
model of the half cylinder (Eq. (5.6), :func:`analysis.models.kinematic.velocity`) with the
concentric rate (§3.8, 4.97e-4 m^3/s) and a kinematic constant B from the residence times.
Each definition's contour in that field is the FCB the thesis's silo would have by that
definition, so the thesis can be placed on the map by the same definitions as every scenario:

- :func:`field_contour`: the offset at each height where the field's speed first falls below
  the definition's threshold (a share of the axis speed; a share of the mean downward speed,
  3.0 mm/s; an absolute speed in pellet diameters per second; ``moved@W``: one pellet diameter
  in ``W`` seconds, in a steady field the speed ``d / W``).
- :func:`traced_fit`: which threshold of each kind reproduces Table 3.6 best, the traced FCB.
- :func:`thesis_regime_numbers`: the regime number (half-width over R at the middle standard
  height, 300 mm) by each definition, for each B.

Speeds are magnitudes ``hypot(u, w)``, as the simulator's truth grid uses. The pellet
diameter is Table 3.2's mean, 4.9 mm: the size an observer sees through the front wall.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from analysis.core.geometry import HalfCylinderGeometry
from analysis.models.kinematic import velocity
from analysis.validation.regime import (
    THESIS_FCB_RADIUS_M,
    THESIS_LEVELS_M,
    THESIS_SILO_RADIUS_M,
)
from silo_io.fcb_definitions import FcbDefinition

#: Table 3.2: mean pellet diameter [m].
PELLET_DIAMETER_M = 0.0049
#: §3.8: concentric volumetric discharge rate of the half cylinder [m^3/s].
CONCENTRIC_RATE_M3_S = 4.97e-4
#: The kinematic constants the thesis's data give [m]: §6.3's 2 x 3.3 mm, the project's fit of
#: the engineering model to Table 3.3 (``silo thesis``), and the pooled centre-line B(z).
B_CANDIDATES_M = (0.0066, 0.00703, 0.0084)
#: The middle standard height [m]: where the regime number is read (300 of 870 mm).
REGIME_HEIGHT_M = 0.3
_OUTLET_DIAMETER_M = 0.065


def thesis_geometry() -> HalfCylinderGeometry:
    """The model silo: a half cylinder of R = 325 mm, 65 mm outlet (§3.2.1).

    Returns
    -------
    HalfCylinderGeometry
    """
    return HalfCylinderGeometry(THESIS_SILO_RADIUS_M, _OUTLET_DIAMETER_M)


def _speed_profile(B_m: float, z_m: float, n: int = 3251) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(0.0, THESIS_SILO_RADIUS_M, n)
    u, w = velocity(thesis_geometry(), s, np.full(n, z_m), CONCENTRIC_RATE_M3_S, B_m)
    return s, np.hypot(u, w)


def mean_downward_speed_m_s() -> float:
    """The half cylinder's mean downward speed, the concentric rate over the plan area:
    4.97e-4 / (pi 0.325^2 / 2) = 3.0 mm/s.

    Returns
    -------
    float
        [m/s]
    """
    return CONCENTRIC_RATE_M3_S / thesis_geometry().plan_area_m2()


def _threshold(defn: FcbDefinition, axis_speed: float) -> float:
    if defn.kind == "relative_speed":
        return defn.value * axis_speed
    if defn.kind == "mean_speed":
        return defn.value * mean_downward_speed_m_s()
    return defn.speed_d_per_s() * PELLET_DIAMETER_M


def field_contour(defn: FcbDefinition, B_m: float, z_m=THESIS_LEVELS_M) -> np.ndarray:
    """The definition's FCB in the thesis's fitted field: per height, the first offset from the
    axis where the speed falls below its threshold (the wall, R, where it never does).

    Parameters
    ----------
    defn : the truth definition
    B_m : the kinematic constant [m]
    z_m : heights [m]

    Returns
    -------
    numpy.ndarray
        offset from the axis [m] per height
    """
    out = []
    for z in np.atleast_1d(np.asarray(z_m, float)):
        s, v = _speed_profile(B_m, float(z))
        thr = _threshold(defn, v[0])
        below = np.nonzero(v < thr)[0]
        if not len(below):
            out.append(THESIS_SILO_RADIUS_M)
        elif below[0] == 0:
            out.append(0.0)
        else:
            k = below[0]
            out.append(float(np.interp(thr, [v[k], v[k - 1]], [s[k], s[k - 1]])))
    return np.array(out)


@dataclass(frozen=True)
class TracedFit:
    """The threshold of one kind whose contour in the fitted field is nearest Table 3.6.

    Attributes
    ----------
    kind : ``relative_speed``, ``mean_speed`` or ``absolute_speed``
    B_m : the kinematic constant of the field [m]
    value : the best threshold: a share of the axis speed [-], of the mean downward speed
        [-], or a speed [d/s]
    speed_mm_per_s : the threshold as a speed [mm/s] (NaN for a share of the axis speed)
    contour_m : the contour at Table 3.6's heights [m]
    rms_m : RMS against Table 3.6 over the heights fitted [m]
    heights_m : the heights fitted [m]
    """

    kind: str
    B_m: float
    value: float
    speed_mm_per_s: float
    contour_m: np.ndarray
    rms_m: float
    heights_m: tuple[float, ...]


def traced_fit(kind: str, B_m: float, z_min_m: float = 0.0) -> TracedFit:
    """The threshold of ``kind`` whose contour fits Table 3.6 best (least RMS over the levels at
    or above ``z_min_m``), by a bounded scalar search on the threshold's logarithm.

    Parameters
    ----------
    kind : ``relative_speed``, ``mean_speed`` or ``absolute_speed`` (``moved@W`` is
        ``absolute_speed@1/W``)
    B_m : the kinematic constant [m]
    z_min_m : the lowest level fitted [m]

    Returns
    -------
    TracedFit
    """
    z = np.array(THESIS_LEVELS_M)
    traced = np.array(THESIS_FCB_RADIUS_M)
    use = z >= z_min_m - 1e-9
    bounds = {
        "relative_speed": (np.log(1e-3), np.log(0.5)),
        "absolute_speed": (-5.0, 2.0),
        "mean_speed": (np.log(0.02), np.log(5.0)),
    }[kind]

    def rms(log_v: float) -> float:
        c = field_contour(FcbDefinition(kind, float(np.exp(log_v))), B_m, z[use])
        return float(np.sqrt(np.mean((c - traced[use]) ** 2)))

    # the RMS is piecewise smooth in the threshold: a coarse scan, then a bounded refinement
    grid = np.linspace(*bounds, 41)
    i = int(np.argmin([rms(g) for g in grid]))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best = minimize_scalar(rms, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4})
    value = float(np.exp(best.x))
    defn = FcbDefinition(kind, value)
    return TracedFit(
        kind=kind,
        B_m=B_m,
        value=value,
        speed_mm_per_s=1000 * _threshold(defn, np.nan) if kind != "relative_speed" else np.nan,
        contour_m=field_contour(defn, B_m, z),
        rms_m=float(best.fun),
        heights_m=tuple(float(v) for v in z[use]),
    )


def thesis_regime_numbers(definitions, B_values_m=B_CANDIDATES_M) -> dict[str, np.ndarray]:
    """The thesis's regime number by each definition: the contour at the middle standard height
    (300 mm) over R, one per kinematic constant.

    Parameters
    ----------
    definitions : the truth definitions (:class:`~silo_io.fcb_definitions.FcbDefinition`)
    B_values_m : kinematic constants [m]

    Returns
    -------
    dict
        definition name -> (len(B_values_m),) regime numbers [-]
    """
    return {
        d.name: np.array([field_contour(d, B, [REGIME_HEIGHT_M])[0] for B in B_values_m])
        / THESIS_SILO_RADIUS_M
        for d in definitions
    }
