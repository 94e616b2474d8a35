"""The thesis and the DEM scenarios compared by what a researcher observes: observables computed
the same way from residence-time tables on both sides, and the scenarios nearest the thesis.

Per level ``k`` = 1-5 of the thesis template (the DEM template is the same, scaled to the fill
and the half width), from the residence times alone:

``fcb/<method>``
    each FCB method's boundary (jump rule, inverted V, CoV peak) over the
    axis-to-wall distance, the mean of the branches [-]
``core_share``
    the share of the level's markers the inverted V classifies as core (§3.5.3), each ring
    weighted alike (a half cylinder's template has more markers on its outer rings than a
    planar one has) [-]
``spread``
    the residence-time spread of the level: the mean over its rings of the ring's coefficient
    of variation (§3.5.3's CoV, Table 3.4) [-]
``centre_T``
    the centre marker's mean residence time over the total discharge time [-] (the centre
    line, §6.3's centre-line method reads B from it)

A table's observables are one vector; the distance between two tables is the RMS of their
differences over the entries both have, each observable scaled by its spread over the
scenarios compared (so no one kind dominates). Tables of several tests are pooled, as the
thesis pooled BDC1-3.
"""

from __future__ import annotations

import math

import numpy as np

from analysis.core.geometry import geometry_of
from analysis.core.tracer_groups import level_heights
from analysis.methods.fcb_cov import cov_peak
from analysis.methods.fcb_inverted_v import inverted_v
from analysis.methods.fcb_jump import jump_rule
from silo_io.residence_table import ResidenceTable

#: The thesis template's levels compared (Table 3.6's).
LEVELS = (1, 2, 3, 4, 5)


def observables(table: ResidenceTable, total_time_s: float) -> dict[str, float]:
    """One table's observables (module docstring).

    Parameters
    ----------
    table : the markers (one test or several pooled)
    total_time_s : the whole discharge [s]

    Returns
    -------
    dict
        ``"<observable>@<level>"`` -> value [-] (NaN where the table gives none)
    """
    geom = geometry_of(table)
    walls = {name: abs(w) for name, w in geom.branches.items()}
    levels, z = level_heights(table)
    out: dict[str, float] = {}
    iv = inverted_v(table, total_time_s)
    methods = {
        "jump rule": jump_rule(table, total_time_s),
        "inverted V": iv,
        "CoV peak": cov_peak(table),
    }
    for name, res in methods.items():
        for k in LEVELS:
            i = np.nonzero(levels == k)[0]
            vals = [abs(res.fcb_m[b][i[0]]) / walls[b] for b in res.fcb_m] if len(i) else []
            out[f"fcb/{name}@{k}"] = (
                float(np.nanmean(vals)) if np.isfinite(vals).any() else math.nan
            )
    ring = rings(table)
    t = np.asarray(table.residence_s, float)
    ok = np.isfinite(t)
    for k in LEVELS:
        m = (table.level == k) & ok
        per_ring = [np.mean(iv.core[m & (ring == r)]) for r in np.unique(ring[m])]
        out[f"core_share@{k}"] = float(np.mean(per_ring)) if per_ring else math.nan
        covs = [
            np.std(t[m & (ring == r)], ddof=1) / np.mean(t[m & (ring == r)])
            for r in range(1, int(ring.max()) + 1)
            if (m & (ring == r)).sum() >= 2
        ]
        out[f"spread@{k}"] = float(np.mean(covs)) if covs else math.nan
        c = m & (ring == 0)
        out[f"centre_T@{k}"] = float(np.mean(t[c])) / total_time_s if c.any() else math.nan
    return out


def rings(table: ResidenceTable) -> np.ndarray:
    """Each marker's ring: the table's own (the thesis's circles, 0 the centre), or where it
    gives none (-1, the synthetic tables) the rank of the marker's distance from the axis among
    the template's distances (0: on the axis).

    Parameters
    ----------
    table : the markers

    Returns
    -------
    numpy.ndarray of int
    """
    ring = np.asarray(table.ring, int)
    if (ring >= 0).all():
        return ring
    dist = np.round(np.abs(np.asarray(table.offset_m, float)), 9)
    return np.searchsorted(np.unique(dist), dist)


def distances(thesis: dict[str, float], scenarios: dict[str, dict[str, float]]) -> dict[str, float]:
    """Each scenario's distance from the thesis over the observables (module docstring).

    Parameters
    ----------
    thesis : the thesis's observables
    scenarios : scenario name -> its observables

    Returns
    -------
    dict
        scenario -> RMS scaled difference [-] (NaN: no observable in common)
    """
    keys = sorted(thesis)
    kinds = {k.split("@")[0] for k in keys}
    scale = {}
    for kind in kinds:
        vals = np.array(
            [v[k] for v in scenarios.values() for k in keys if k.startswith(kind + "@")], float
        )
        sd = float(np.nanstd(vals)) if np.isfinite(vals).sum() > 1 else math.nan
        scale[kind] = sd if sd > 0 else math.nan
    out = {}
    for name, obs in scenarios.items():
        d = [(obs.get(k, math.nan) - thesis[k]) / scale[k.split("@")[0]] for k in keys]
        d = np.array(d, float)
        out[name] = float(np.sqrt(np.nanmean(d**2))) if np.isfinite(d).any() else math.nan
    return out
