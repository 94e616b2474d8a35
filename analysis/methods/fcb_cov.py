"""Flow channel boundary by the CoV-peak rule (Zhang 1997, 3.5.3, Fig. 3.14).

Tracers at one distance from the outlet axis (a circle in axisymmetric data, the +-x pair on
one side in planar data), pooled over repeated tests, scatter most where the FCB passes
through them. Per level, the coefficient of variation ``c_j`` of each distance ``r_j`` is
computed; at the peak ``r_p`` the FCB is placed in a band one tracer spacing ``s`` wide,
positioned by linear weighting with the CoVs either side of the peak:

.. math::

    r_c = \\frac{c_{p-1} (r_p - s/2) + c_{p+1} (r_p + s/2)}{c_{p-1} + c_{p+1}},
    \\qquad \\text{band} = [r_c - s/2,\\ r_c + s/2]

so the band leans towards the neighbour that scatters more, and sits centred on the peak
when both scatter alike. A missing neighbour (peak at the first or last distance) has weight
zero; a level whose distances all have fewer than two recorded times, or whose CoVs are all
zero, has no answer. Never-left tracers are left out of the CoV (they have no time); the
tracer spacing ``s`` is the median gap between the distances of the level.

In planar data the two sides are treated separately (branches ``left`` and ``right``), the
centre tracer belonging to both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from analysis.core.tracer_groups import branch_masks, check_usable, distances, level_heights
from silo_io.residence_table import ResidenceTable


@dataclass
class CovPeakResult:
    """Attributes: ``z_m`` (n_levels,); per branch ``fcb_m`` (band centre), ``band_lo_m``,
    ``band_hi_m``, ``peak_m`` [m], ``cov`` (list of (distances, CoVs) per level), and
    ``no_answer`` (levels without a peak)."""

    z_m: np.ndarray
    fcb_m: dict = field(default_factory=dict)
    band_lo_m: dict = field(default_factory=dict)
    band_hi_m: dict = field(default_factory=dict)
    peak_m: dict = field(default_factory=dict)
    cov: dict = field(default_factory=dict)
    no_answer: dict = field(default_factory=dict)


def band_from_peak(r: np.ndarray, c: np.ndarray, spacing: float) -> tuple[float, float, float]:
    """The FCB band around a level's CoV peak.

    Parameters
    ----------
    r : the rings' distances from the outlet axis [m], increasing
    c : the CoV of the residence times at each [%] (NaN: fewer than two markers)
    spacing : the ring spacing [m]

    Returns
    -------
    tuple of float
        (band centre, the peak ring's distance, band half width) [m]: the centre weighted
        toward the neighbouring ring with the larger CoV
    """
    p = int(np.nanargmax(c))
    c_in = c[p - 1] if p > 0 and np.isfinite(c[p - 1]) else 0.0
    c_out = c[p + 1] if p + 1 < len(c) and np.isfinite(c[p + 1]) else 0.0
    if c_in + c_out == 0:
        centre = r[p]
    else:
        centre = (c_in * (r[p] - spacing / 2) + c_out * (r[p] + spacing / 2)) / (c_in + c_out)
    return float(centre), float(r[p]), spacing / 2


def ring_covs(distance_m: np.ndarray, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The CoV of the recorded times at each distance (ring) of one level and branch.

    Every ring at once: the sums by ``np.bincount``, which adds in the markers' order as
    ``ndarray.mean`` and ``ndarray.std`` do on a ring of up to eight markers (numpy sums
    longer arrays pairwise), so up to eight a ring (three repeats of a planar template) each
    CoV is theirs to the bit; a bootstrap calls this ~10^4 times (issue 14 item 6).

    Parameters
    ----------
    distance_m : (n,) each marker's distance from the outlet axis [m]
    times_s : (n,) its residence time [s], finite

    Returns
    -------
    r : (k,) the rings' distances, increasing [m]
    c : (k,) ``100 std(ddof=1) / mean`` of each ring's times [%]; NaN where a ring has
        fewer than two markers or a mean not above zero
    """
    r, ring = np.unique(distance_m, return_inverse=True)
    n = np.bincount(ring, minlength=len(r))  # >= 1: every ring is some marker's distance
    mean = np.bincount(ring, weights=times_s, minlength=len(r)) / n
    dev = times_s - mean[ring]
    with np.errstate(invalid="ignore", divide="ignore"):
        var = np.bincount(ring, weights=dev * dev, minlength=len(r)) / (n - 1)
        c = 100 * np.sqrt(var) / mean
    return r, np.where((n >= 2) & (mean > 0), c, np.nan)


def cov_peak(table: ResidenceTable) -> CovPeakResult:
    """The CoV-peak FCB of a residence-time table pooled over its tests (any geometry).

    Parameters
    ----------
    table : residence times [s] and offsets from the outlet axis [m]; two or more markers a
        ring give a CoV

    Returns
    -------
    CovPeakResult
        per branch, the band's centre (the FCB), ends and peak ring [m] at each level
    """
    check_usable(table, "CoV peak")
    levels, z = level_heights(table)
    out = CovPeakResult(z_m=z)
    dist_all = distances(table)
    for name, side in branch_masks(table).items():
        centre, lo, hi, peak = (np.full(len(levels), np.nan) for _ in range(4))
        covs, missing = [], []
        for i, lv in enumerate(levels):
            m = (table.level == lv) & side & np.isfinite(table.residence_s)
            r, c = ring_covs(dist_all[m], table.residence_s[m])
            covs.append((r, c))
            if len(r) < 2 or not np.isfinite(c).any() or np.nanmax(c) <= 0:
                missing.append(int(lv))
                continue
            spacing = float(np.median(np.diff(r)))
            centre[i], peak[i], half = band_from_peak(r, c, spacing)
            lo[i], hi[i] = centre[i] - half, centre[i] + half
        out.fcb_m[name], out.band_lo_m[name], out.band_hi_m[name] = centre, lo, hi
        out.peak_m[name], out.cov[name], out.no_answer[name] = peak, covs, missing
    return out
