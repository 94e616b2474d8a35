"""Intervals on the FCB methods' estimates (issue 14 item 2), per level and branch.

Each FCB method already brackets its answer between two rings of markers, and that bracket is
the interval it states:

==============  =====================================================================
method          interval
==============  =====================================================================
jump rule       the bracketing rings: the last ring before the jump (``inner_m``) to
                the first ring after it (``outer_m``); the FCB is placed between them
inverted V      the same bracket: the outermost core ring reached from the axis
                without a gap to the next ring
CoV peak        the CoV band: the peak ring's neighbourhood, ``band_lo_m`` to
                ``band_hi_m`` (half a ring spacing either side of the band centre)
==============  =====================================================================

None of these is a probability interval: a bracket at the ring resolution claims that the
boundary lies between two rings, nothing about how often. The scorecard therefore states the
jump rule's bracket, and for the inverted V and the CoV peak a percentile bootstrap over
markers (:func:`bootstrap_interval`, nominal 90 %). The scorecard therefore measures
each one's coverage against the truth (:func:`coverage`), and reports it beside the width in
particle diameters; an interval whose measured coverage misses 0.8-0.95 is reported as
uncalibrated with that number (``docs/validation.md``). The stream-tube fan's interval is
the next step (issue 14).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from analysis.core.tracer_groups import on_heights


@dataclass(frozen=True)
class FcbInterval:
    """An FCB interval per branch: ``lo_m``, ``hi_m`` branch -> (n_levels,) distances from the
    outlet axis [m] (NaN where the method gives none) at heights ``z_m`` [m]; ``how``: what the
    interval is (module docstring)."""

    z_m: np.ndarray
    lo_m: dict
    hi_m: dict
    how: str


def fcb_interval(result) -> FcbInterval | None:
    """The interval a method's result states (module docstring).

    Parameters
    ----------
    result : an FCB method's result (bracketing rings: ``inner_m``/``outer_m``; a CoV band:
        ``band_lo_m``/``band_hi_m``)

    Returns
    -------
    FcbInterval or None
        distances from the axis [m]; None if the result states no interval
    """
    if hasattr(result, "inner_m") and hasattr(result, "outer_m"):
        lo, hi, how = result.inner_m, result.outer_m, "bracketing rings"
    elif hasattr(result, "band_lo_m") and hasattr(result, "band_hi_m"):
        lo, hi, how = result.band_lo_m, result.band_hi_m, "CoV band"
    else:
        return None
    return FcbInterval(
        np.asarray(result.z_m, float),
        {b: np.abs(np.asarray(v, float)) for b, v in lo.items()},
        {b: np.abs(np.asarray(v, float)) for b, v in hi.items()},
        how,
    )


@dataclass(frozen=True)
class Coverage:
    """How often an interval holds the truth (:func:`coverage`).

    Attributes
    ----------
    covered : levels and branches whose interval holds the truth [-]
    n : levels and branches where both the interval and the truth exist [-]
    coverage : ``covered / n`` [-] (NaN when ``n`` is 0)
    width_m : mean width of those intervals [m]
    """

    covered: int
    n: int
    coverage: float
    width_m: float


#: No interval, or nothing to score it on.
NO_COVERAGE = Coverage(0, 0, float("nan"), float("nan"))


def coverage(interval: FcbInterval, truth_m: dict) -> Coverage:
    """How often the interval holds the truth.

    Parameters
    ----------
    interval : the method's interval
    truth_m : branch -> (n_levels,) truth FCB distances from the axis [m] at the same heights
        (NaN where the truth has none)

    Returns
    -------
    Coverage
    """
    covered, n, widths = 0, 0, []
    for branch, lo in interval.lo_m.items():
        hi = interval.hi_m[branch]
        tr = np.abs(np.asarray(truth_m[branch], float))
        a, b = np.minimum(lo, hi), np.maximum(lo, hi)
        ok = np.isfinite(a) & np.isfinite(b) & np.isfinite(tr)
        covered += int(np.sum((tr[ok] >= a[ok]) & (tr[ok] <= b[ok])))
        n += int(ok.sum())
        widths += (b[ok] - a[ok]).tolist()
    return Coverage(
        covered,
        n,
        covered / n if n else float("nan"),
        float(np.mean(widths)) if widths else float("nan"),
    )


#: Bootstrap resamples per interval, and the interval's nominal coverage.
N_BOOT = 200
LEVEL = 0.9


def bootstrap_interval(
    method,
    table,
    *,
    n_boot: int = N_BOOT,
    level: float = LEVEL,
    seed: int = 0,
    errors: tuple[type[Exception], ...] = (ValueError,),
    estimate=None,
) -> FcbInterval:
    """A percentile bootstrap interval over markers for an FCB method (issue 14 item 2).

    The markers of each level and side of the axis (all tests pooled in the table) are
    resampled with replacement, as many as the stratum has, the method is run on each resample,
    and the interval is the ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles of the
    resampled FCB distances per level and branch (NaN where fewer than half the resamples give
    an answer). It carries both the scatter of the times (the lines of the inverted V, the
    CoVs) and the ring resolution (a resample that drops a ring moves the boundary to the next
    one).

    Parameters
    ----------
    method : callable of a :class:`~silo_io.residence_table.ResidenceTable` returning a result
        with ``z_m`` and ``fcb_m`` (e.g. ``lambda t: inverted_v(t, T)``)
    table : the markers
    n_boot : resamples
    level : nominal coverage [-]
    seed : random seed (deterministic)
    errors : the exceptions that mean a resample has no answer (it is skipped); any other
        propagates
    estimate : ``method(table)`` when the caller already has it (it sets the heights; the
        stream-tube fan's costs a fit), else computed here

    Returns
    -------
    FcbInterval
        distances from the axis [m] at the method's level heights
    """
    rng = np.random.default_rng(seed)
    # strata: each level's left markers, axis markers and right markers, so a resample keeps
    # the template's balance across the axis
    side = np.sign(np.round(np.asarray(table.offset_m, float), 9))
    groups = [
        g
        for lv in np.unique(table.level)
        for sd in (-1.0, 0.0, 1.0)
        if len(g := np.nonzero((table.level == lv) & (side == sd))[0])
    ]
    base = method(table) if estimate is None else estimate
    z = np.asarray(base.z_m, float)
    draws = {b: np.full((n_boot, len(z)), np.nan) for b in base.fcb_m}
    for k in range(n_boot):
        # rng.choice(g, len(g), replace=True) without its checks, the same draws (numpy's
        # Generator.choice takes integers(0, len(g), size, dtype=int64) and indexes) at half
        # the cost: 200 resamples of ~50 strata are ~10^4 draws a scoring (issue 14 item 6)
        draw = [g[rng.integers(0, len(g), size=len(g), dtype=np.int64)] for g in groups]
        idx = np.concatenate(draw)
        try:
            res = method(table.select(np.sort(idx)))
        except errors:  # a resample the method cannot answer from (too few distances)
            continue
        zr = np.asarray(res.z_m, float)
        for b, v in res.fcb_m.items():
            if b in draws:
                draws[b][k] = (
                    np.interp(z, zr, np.abs(v), left=np.nan, right=np.nan) if len(zr) else np.nan
                )
    q = ((1 - level) / 2 * 100, (1 + level) / 2 * 100)
    lo, hi = {}, {}
    for b, d in draws.items():
        ok = np.isfinite(d).sum(0) >= n_boot / 2
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN levels
            qs = np.nanpercentile(d, q, axis=0)
        lo[b] = np.where(ok, qs[0], np.nan)
        hi[b] = np.where(ok, qs[1], np.nan)
    return FcbInterval(z, lo, hi, f"bootstrap over markers, {level:.0%}")


def on_levels(interval: FcbInterval, z_m) -> FcbInterval:
    """The interval at other heights: a pooled method's interval on one run's levels.

    Parameters
    ----------
    interval : the interval
    z_m : the heights wanted [m]

    Returns
    -------
    FcbInterval
        at ``z_m`` (NaN at a height the interval does not have)
    """
    z = np.asarray(z_m, float)

    def pick(v):
        return on_heights(v, interval.z_m, z)

    return FcbInterval(
        z,
        {b: pick(v) for b, v in interval.lo_m.items()},
        {b: pick(v) for b, v in interval.hi_m.items()},
        interval.how,
    )
