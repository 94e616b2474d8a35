"""Flow channel boundary by inverted-V (two-band) classification (Zhang 1997, 3.5.3, Figs 3.12-3.13).

Residence time against initial height forms an inverted V: core tracers leave sooner the
lower they start (time rising with height), feeding-zone tracers wait until the falling top
surface reaches them (time falling with height). The thesis classified tracers by eye; the
rule here is objective:

1. The *core branch* is anchored on the centre-line tracers (at each level the tracers
   nearest the outlet axis: offset 0 for a concentric outlet): a straight line
   ``T = a_c + b_c z`` fitted to them (they are core by definition).
2. The *feeding branch* starts as the line fitted to the outermost tracers' times.
3. Every tracer is assigned to the branch whose line is nearer to its time at its height
   (absolute difference); both lines are refitted to their members (the core line keeps the
   centre-line tracers) and step 3 repeats until no tracer changes branch (at most 50 rounds).
4. Per level and branch of the silo (planar: left and right of the axis; axisymmetric: radial)
   the FCB lies between the outermost core tracer and the innermost feeding tracer beyond it;
   the estimate is the midpoint. A level whose tracers are all core (the channel reaches the
   wall) or none beyond the centre is core has no answer.

Tracers that never left count as feeding-zone tracers that stayed to the end (time = total
discharge time), as in the jump rule. Tests are pooled; at each distance the mean is used for
the FCB interval, so a distance is core when most of its pooled tracers are.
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
class InvertedVResult:
    """Attributes: ``z_m`` (n_levels,); ``core`` (n_tracers,) bool classification of the table's
    rows; ``core_line``, ``feed_line`` (intercept [s], slope [s/m]); per branch ``inner_m``,
    ``outer_m``, ``fcb_m`` [m] and ``no_answer`` (levels)."""

    z_m: np.ndarray
    core: np.ndarray
    core_line: tuple
    feed_line: tuple
    inner_m: dict = field(default_factory=dict)
    outer_m: dict = field(default_factory=dict)
    fcb_m: dict = field(default_factory=dict)
    no_answer: dict = field(default_factory=dict)


def _line(z, t):
    if len(z) < 2 or np.ptp(z) == 0:
        return float(np.mean(t)), 0.0
    b, a = np.polyfit(z, t, 1)
    return float(a), float(b)


def classify(
    z: np.ndarray, t: np.ndarray, centre: np.ndarray, outer: np.ndarray, max_rounds: int = 50
) -> tuple[np.ndarray, tuple, tuple]:
    """Two-line classification of (z, t) points into the core and the feed.

    Parameters
    ----------
    z : heights [m]
    t : residence times [s]
    centre, outer : masks of the points that start the core and the feed lines (the centre
        one always stays in the core)
    max_rounds : reassignments before giving up on a fixed point

    Returns
    -------
    core : numpy.ndarray of bool
        the points nearer the core line
    core_line, feed_line : tuple of float
        (intercept [s], slope [s/m]) of each line's least-squares fit
    """
    core_line = _line(z[centre], t[centre])
    feed_line = _line(z[outer], t[outer])
    core = None
    for _ in range(max_rounds):
        d_core = np.abs(t - (core_line[0] + core_line[1] * z))
        d_feed = np.abs(t - (feed_line[0] + feed_line[1] * z))
        new = (d_core <= d_feed) | centre
        if core is not None and np.array_equal(new, core):
            break
        core = new
        core_line = _line(z[core], t[core])
        if (~core).sum() >= 2:
            feed_line = _line(z[~core], t[~core])
    return core, core_line, feed_line


def _rings(level: np.ndarray, dist: np.ndarray, core: np.ndarray):
    """The rings (level, distance) of some markers, sorted by level then distance: each
    ring's level, distance [m] and whether most of its markers (pooled over tests) are core.
    Per level, the same rings and shares as ``np.unique`` of that level's distances and the
    ``np.bincount`` of its core markers (integer counts: the same numbers in any order)."""
    order = np.lexsort((dist, level))
    lv, d, c = level[order], dist[order], core[order]
    new = np.ones(len(lv), bool)
    new[1:] = (lv[1:] != lv[:-1]) | (d[1:] != d[:-1])
    ring = np.cumsum(new) - 1
    is_core = np.bincount(ring, weights=c) / np.bincount(ring) > 0.5
    return lv[new], d[new], is_core


def inverted_v(table: ResidenceTable, total_time_s: float) -> InvertedVResult:
    """The inverted-V FCB of a residence-time table (tests pooled; any geometry).

    Parameters
    ----------
    table : residence times [s] and offsets from the outlet axis [m]
    total_time_s : the whole discharge [s]; a marker that never left counts as leaving then

    Returns
    -------
    InvertedVResult
        per branch and level, the last core ring and the first feed ring (the bracket) and
        their midpoint, the FCB [m]
    """
    # two lines need a centre and an outer group
    check_usable(table, "inverted V", total_time_s, min_distances=2)
    t = times_or_total(table, total_time_s)
    dist = distances(table)
    # the anchor: at each level the tracers nearest the outlet axis (the centre line itself for
    # a concentric outlet; the nearest radial-line tracers above an eccentric one)
    levels, z = level_heights(table)
    at_level = np.searchsorted(levels, table.level)
    nearest = np.full(len(levels), np.inf)  # each level's distance nearest the axis
    np.minimum.at(nearest, at_level, dist)
    centre = dist == nearest[at_level]
    outer = dist == dist.max()
    core, cl, fl = classify(table.z_m, t, centre, outer)
    out = InvertedVResult(z_m=z, core=core, core_line=cl, feed_line=fl)
    for name, side in branch_masks(table).items():
        inner, outer_d = np.full(len(levels), np.nan), np.full(len(levels), np.nan)
        missing = []
        # the share of core markers at each level's distances, every level in one pass (a
        # bootstrap asks 200 times)
        ring_level, ring_m, ring_core = _rings(table.level[side], dist[side], core[side])
        starts = np.searchsorted(ring_level, levels, side="left")
        ends = np.searchsorted(ring_level, levels, side="right")
        for i, lv in enumerate(levels):
            r, is_core = ring_m[starts[i] : ends[i]], ring_core[starts[i] : ends[i]]
            # outermost core distance reached from the centre without a gap
            k = 0
            while k + 1 < len(r) and is_core[k + 1]:
                k += 1
            if not len(r) or not is_core[0] or k + 1 >= len(r):  # no markers on this side
                missing.append(int(lv))
                continue
            inner[i], outer_d[i] = r[k], r[k + 1]
        out.inner_m[name], out.outer_m[name] = inner, outer_d
        out.fcb_m[name] = (inner + outer_d) / 2
        out.no_answer[name] = missing
    return out
