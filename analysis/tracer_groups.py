"""Grouping tracers for the FCB methods: branches of the silo and distances from the outlet."""

from __future__ import annotations

import numpy as np

from silo_io.residence_table import ResidenceTable


def branch_masks(table: ResidenceTable) -> dict[str, np.ndarray]:
    """Row masks of the silo's branches: planar data give ``left`` (offsets <= 0) and ``right``
    (offsets >= 0), the centre tracer in both; axisymmetric data one ``radial`` branch."""
    if table.geometry.get("kind") == "planar":
        return {"left": table.offset_m <= 0, "right": table.offset_m >= 0}
    return {"radial": np.ones(len(table), bool)}


def distances(table: ResidenceTable) -> np.ndarray:
    """Distance of each row's tracer from the outlet axis [m], rounded so equal ones group."""
    return np.round(np.abs(table.offset_m), 9)


def level_heights(table: ResidenceTable) -> tuple[np.ndarray, np.ndarray]:
    """(levels, their heights z [m]) in ascending order."""
    levels = np.unique(table.level)
    return levels, np.array([table.z_m[table.level == lv][0] for lv in levels])


def times_or_total(table: ResidenceTable, total_time_s: float) -> np.ndarray:
    """Residence times [s] with never-left tracers (blank, NaN) counted as having stayed to the
    end of the discharge, ``total_time_s``."""
    return np.where(np.isfinite(table.residence_s), table.residence_s, total_time_s)
