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
boundary lies between two rings, nothing about how often. The scorecard therefore measures
each one's coverage against the truth (:func:`coverage`), and reports it beside the width in
particle diameters; an interval whose measured coverage misses 0.8-0.95 is reported as
uncalibrated with that number (``docs/validation.md``). Bootstrap intervals for the pooled
methods and the stream-tube fan are the next step (issue 14).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
    """The interval a method's result states (module docstring), or None if it states none."""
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


def coverage(interval: FcbInterval, truth_m: dict) -> dict:
    """How often the interval holds the truth.

    Parameters
    ----------
    interval : the method's interval
    truth_m : branch -> (n_levels,) truth FCB distances from the axis [m] at the same heights
        (NaN where the truth has none)

    Returns
    -------
    dict with ``covered`` and ``n`` (levels and branches where both the interval and the truth
    exist), ``coverage`` (their ratio, NaN when ``n`` is 0) and ``width_m`` (the mean width of
    those intervals [m])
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
    return {
        "covered": covered,
        "n": n,
        "coverage": covered / n if n else float("nan"),
        "width_m": float(np.mean(widths)) if widths else float("nan"),
    }
