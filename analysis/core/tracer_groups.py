"""Grouping tracers for the FCB methods: branches of the silo and distances from the outlet."""

from __future__ import annotations

import numpy as np

from analysis.core.geometry import header_coordinates
from silo_io.residence_table import ResidenceTable


class AnalysisInputError(ValueError):
    """A table or argument no method can answer from; the message is one line naming the
    method and what was expected (issue 12 item 6)."""


def check_usable(
    table: ResidenceTable, method: str, total_time_s: float | None = None, min_distances: int = 1
) -> None:
    """Refuse a table a method cannot answer from, instead of a crash or a plausible wrong FCB.

    Parameters
    ----------
    table : the residence times
    method : the method's name, for the message
    total_time_s : the total discharge time [s] the method counts never-left markers as, if
        it takes one: must be finite, > 0 and not shorter than the longest residence time
        (by more than 10 %)
    min_distances : distinct distances from the outlet axis the method needs
    """
    if len(table) == 0:
        raise AnalysisInputError(
            f"{method}: the table has no rows; expected markers' residence times"
        )
    t = np.asarray(table.residence_s, float)
    if not np.isfinite(t).any():
        raise AnalysisInputError(
            f"{method}: none of the table's {len(table)} markers has a "
            "residence time (all blank); expected at least one that left"
        )
    if total_time_s is not None:
        if not (np.isfinite(total_time_s) and total_time_s > 0):
            raise AnalysisInputError(
                f"{method}: total discharge time {total_time_s!r} s; expected a finite time > 0"
            )
        # 10 % slack: the thesis's own BDC tables record a last marker at 233 s of a 232.5 s
        # discharge (timing rounded); a total far below the times is a wrong unit or column
        if total_time_s < 0.9 * np.nanmax(t):
            raise AnalysisInputError(
                f"{method}: total discharge time {total_time_s:g} s is "
                f"shorter than the longest residence time {np.nanmax(t):g} s"
            )
    n_dist = len(np.unique(distances(table)))
    if n_dist < min_distances:
        raise AnalysisInputError(
            f"{method}: markers at {n_dist} distance(s) from the outlet "
            f"axis; expected at least {min_distances}"
        )


def branch_masks(table: ResidenceTable) -> dict[str, np.ndarray]:
    """Row masks of the silo's branches.

    Parameters
    ----------
    table : the markers

    Returns
    -------
    dict of str to numpy.ndarray of bool
        planar data: ``left`` (offsets <= 0) and ``right`` (offsets >= 0), the centre tracer in
        both; axisymmetric data: one ``radial`` branch
    """
    if header_coordinates(table.geometry) == "cartesian":
        return {"left": table.offset_m <= 0, "right": table.offset_m >= 0}
    return {"radial": np.ones(len(table), bool)}


def distances(table: ResidenceTable) -> np.ndarray:
    """Distance of each row's tracer from the outlet axis, rounded (to 1 nm) so equal ones group.

    Parameters
    ----------
    table : the markers

    Returns
    -------
    numpy.ndarray
        [m]
    """
    return np.round(np.abs(table.offset_m), 9)


def level_heights(table: ResidenceTable) -> tuple[np.ndarray, np.ndarray]:
    """The table's levels and their heights, in ascending order.

    Parameters
    ----------
    table : the markers

    Returns
    -------
    levels : numpy.ndarray of int
    z_m : numpy.ndarray
        each level's height [m]
    """
    # each level's first row (np.unique's return_index), as a scan of every level would find
    levels, first = np.unique(table.level, return_index=True)
    return levels, np.asarray(table.z_m, float)[first]


def on_heights(values, z_from_m, z_to_m) -> np.ndarray:
    """Values given at some heights, taken at others that match one of them exactly (to 1 nm): a
    pooled result on one run's levels (a run may lack a level the others have).

    Parameters
    ----------
    values : the values at ``z_from_m``
    z_from_m : their heights [m]
    z_to_m : the heights wanted [m]

    Returns
    -------
    numpy.ndarray
        the values at ``z_to_m``, NaN where no height matches
    """
    zf, v = np.asarray(z_from_m, float), np.asarray(values, float)
    out = np.full(len(np.atleast_1d(z_to_m)), np.nan)
    for k, zi in enumerate(np.atleast_1d(np.asarray(z_to_m, float))):
        if len(zf) and np.min(np.abs(zf - zi)) < 1e-9:
            out[k] = v[int(np.argmin(np.abs(zf - zi)))]
    return out


def times_or_total(table: ResidenceTable, total_time_s: float) -> np.ndarray:
    """Residence times with never-left tracers counted as having stayed to the end.

    Parameters
    ----------
    table : the markers (blank, NaN: never left)
    total_time_s : the end of the discharge [s]

    Returns
    -------
    numpy.ndarray
        [s]
    """
    return np.where(np.isfinite(table.residence_s), table.residence_s, total_time_s)
