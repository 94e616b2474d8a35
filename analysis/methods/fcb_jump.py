"""Flow channel boundary by the jump rule (Zhang 1997, 3.5.3; 4.5.2.3).

At each level the tracers are taken in order of their distance from the outlet axis; the
FCB lies between the first pair of neighbours whose residence times differ by more than a
fraction (the thesis: one third) of the total discharge time. Inside the channel residence
times are short; just outside they jump to nearly the whole discharge.

Rules used here, where the thesis is not explicit:

- tracers at the same distance (a circle, or a ``+-x`` pair on one side of a planar outlet)
  are pooled over every test given, by their mean recorded residence time;
- a tracer that never left counts as having stayed to the end (its residence time is taken
  as the total discharge time), since a blank means it was still in the silo;
- planar data give two branches, left (offsets <= 0) and right (offsets >= 0), the centre
  tracer belonging to both; axisymmetric data give one (offsets are radii);
- a level with no jump gets no value (NaN) and is listed in ``no_answer``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from analysis.core.tracer_groups import (
    branch_masks,
    check_usable,
    distances,
    level_heights,
    times_or_total,
)
from silo_io.residence_table import ResidenceTable


@dataclass
class JumpRuleResult:
    """FCB by the jump rule, per level and branch.

    Attributes
    ----------
    z_m : (n_levels,) level heights [m]
    inner_m, outer_m : dict branch -> (n_levels,) distances from the outlet axis [m] of the
        last tracer inside and the first outside the channel (NaN where no jump)
    fcb_m : dict branch -> (n_levels,) midpoint of that interval [m]
    no_answer : dict branch -> list of levels without a jump
    """

    z_m: np.ndarray
    inner_m: dict = field(default_factory=dict)
    outer_m: dict = field(default_factory=dict)
    fcb_m: dict = field(default_factory=dict)
    no_answer: dict = field(default_factory=dict)


def jump_rule(
    table: ResidenceTable, total_time_s: float, fraction: float = 1 / 3
) -> JumpRuleResult:
    """The jump-rule FCB of a residence-time table (any geometry; see the module docstring).

    Parameters
    ----------
    table : residence times [s], offsets from the outlet axis [m]
    total_time_s : total discharge time [s]; never-left tracers count as this
    fraction : jump threshold as a fraction of ``total_time_s`` (thesis: 1/3) [-]

    Returns
    -------
    JumpRuleResult
        per branch and level, the rings either side of the jump and their midpoint, the FCB [m]
    """
    check_usable(table, "jump rule", total_time_s)
    levels, z = level_heights(table)
    out = JumpRuleResult(z_m=z)
    threshold = fraction * total_time_s
    t = times_or_total(table, total_time_s)
    dist_all = distances(table)
    for name, side in branch_masks(table).items():
        inner, outer = np.full(len(levels), np.nan), np.full(len(levels), np.nan)
        missing = []
        for i, lv in enumerate(levels):
            m = (table.level == lv) & side
            dist = dist_all[m]
            d_sorted = np.unique(dist)
            means = np.array([t[m][dist == d].mean() for d in d_sorted])
            jumps = np.nonzero(np.abs(np.diff(means)) > threshold)[0]
            if len(jumps) == 0:
                missing.append(int(lv))
                continue
            j = jumps[0]
            inner[i], outer[i] = d_sorted[j], d_sorted[j + 1]
        out.inner_m[name], out.outer_m[name] = inner, outer
        out.fcb_m[name] = (inner + outer) / 2
        out.no_answer[name] = missing
    return out
