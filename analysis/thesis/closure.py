"""The closure test: the thesis's residence-time FCB, corrected by what the testbed learned in
DEM, against the FCB the thesis traced (Table 3.6).

Only the thesis's own data hold both residence times and a traced FCB, so this is the
testbed's one test against real ground truth. The chain:

1. Each method's FCB from BDC1-3 (:func:`analysis.report.residence.compute_dataset`), per
   level, as a distance from the axis.
2. In DEM, the scenarios around the thesis on the regime map, scored against the
   traced-equivalent truth (:data:`silo_io.fcb_definitions.TRACED_EQUIVALENT`): each
   method's errors ``|estimate| - |truth|`` per level, sides and repeats pooled, in half
   widths (``thresholds[method].by_level[definition]`` of their scorecards; any definition of
   the sweep can stand in for the traced-equivalent, to see which one the correction
   transfers with). Half widths, because
   the tracer template scales with the half width (rings at 0.18-0.92 R) and a method's
   resolution is its ring spacing; levels by number, because the template's levels scale
   with the fill.
3. At the thesis's regime number, the error distribution of each level is interpolated
   between the two scenarios that bracket it (quantile by quantile, linear in the regime
   number; the nearest scenario alone outside their range). The corrected FCB is the raw
   estimate less the mean error, times R; its 90 % interval is the raw estimate less the 95th
   and 5th percentiles of the error.
4. Against Table 3.6: the RMS before and after the correction, and whether each level's
   interval holds the traced FCB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from silo_io.fcb_definitions import TRACED_EQUIVALENT

#: The interval's probability [-].
LEVEL = 0.9


@dataclass(frozen=True)
class LevelError:
    """A method's DEM error at one level at the thesis's regime number [half widths].

    Attributes
    ----------
    mean, lo, hi : the mean error and its 5 % and 95 % quantiles
    n : the errors behind it (both scenarios')
    """

    mean: float
    lo: float
    hi: float
    n: int


def _quantiles(errors) -> tuple[float, float, float]:
    e = np.asarray(errors, float)
    return float(np.mean(e)), *(
        float(q) for q in np.quantile(e, [(1 - LEVEL) / 2, (1 + LEVEL) / 2])
    )


def bracket(regimes, target: float) -> list[tuple[int, float]]:
    """The scenarios interpolated at ``target``: the two whose regime numbers bracket it, with
    linear weights, or the nearest alone outside their range.

    Parameters
    ----------
    regimes : each scenario's regime number [-]
    target : the regime number to read at [-]

    Returns
    -------
    list of (int, float)
        (index into ``regimes``, weight); the weights sum to 1
    """
    order = np.argsort(regimes)
    r = np.asarray(regimes, float)[order]
    if target <= r[0] or len(r) == 1:
        return [(int(order[0]), 1.0)]
    if target >= r[-1]:
        return [(int(order[-1]), 1.0)]
    k = int(np.searchsorted(r, target))
    w = (target - r[k - 1]) / (r[k] - r[k - 1])
    return [(int(order[k - 1]), 1 - w), (int(order[k]), w)]


def level_errors(
    scorecards: list[dict], regime_number: float, definition: str = TRACED_EQUIVALENT.name
) -> tuple[dict[str, dict[int, LevelError]], list[tuple[str, float]]]:
    """Each method's error per level at a regime number, from scorecards around it (step 3 of
    the module docstring).

    Parameters
    ----------
    scorecards : ``scorecard.json`` contents (``scenario``, ``regime_number``, ``thresholds``)
    regime_number : where to read them [-]
    definition : the truth the errors are against (a sweep name)

    Returns
    -------
    errors : method -> level number -> :class:`LevelError`
    sources : (scenario, weight) of the scorecards used
    """
    usable = [s for s in scorecards if s.get("thresholds") and s.get("regime_number")]
    if not usable:
        raise ValueError("closure: no scorecard with threshold scores and a regime number")
    regimes = [float(s["regime_number"]["mean"]) for s in usable]
    picks = bracket(regimes, regime_number)
    out: dict = {}
    methods = set.intersection(*(set(usable[i]["thresholds"]) for i, _ in picks))
    for m in sorted(methods):
        per = [
            (usable[i]["thresholds"][m].get("by_level") or {}).get(definition) or {}
            for i, _ in picks
        ]
        levels = set.intersection(*(set(p) for p in per))
        for lv in sorted(levels, key=int):
            qs = [(_quantiles(p[lv]), len(p[lv])) for p in per]
            mean, lo, hi = (sum(w * q[0][j] for (_, w), q in zip(picks, qs)) for j in range(3))
            out.setdefault(m, {})[int(lv)] = LevelError(mean, lo, hi, sum(q[1] for q in qs))
    return out, [(usable[i]["scenario"], w) for i, w in picks]


@dataclass(frozen=True)
class ClosureMethod:
    """One method's closure test.

    Attributes
    ----------
    z_m : (n,) the levels with a traced FCB [m]
    traced_m : (n,) Table 3.6 [m]
    raw_m : (n,) the method's FCB from the residence times [m] (NaN: no answer)
    corrected_m : (n,) less the DEM's mean error [m]
    lo_m, hi_m : (n,) its 90 % interval [m]
    covered : (n,) whether the interval holds Table 3.6
    rms_raw_m, rms_corrected_m : RMS against Table 3.6 over the levels with both [m]
    """

    z_m: np.ndarray
    traced_m: np.ndarray
    raw_m: np.ndarray
    corrected_m: np.ndarray
    lo_m: np.ndarray
    hi_m: np.ndarray
    covered: np.ndarray
    rms_raw_m: float
    rms_corrected_m: float


@dataclass(frozen=True)
class Closure:
    """The closure test of every method that answers.

    Attributes
    ----------
    regime_number : the thesis's regime number it was read at [-]
    sources : (scenario, weight) of the DEM scorecards interpolated
    methods : method -> :class:`ClosureMethod`
    """

    regime_number: float
    sources: list
    methods: dict = field(default_factory=dict)


def _rms(a: np.ndarray, b: np.ndarray) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    return float(np.sqrt(np.mean((a[ok] - b[ok]) ** 2))) if ok.any() else math.nan


def closure_test(
    estimates_m: dict[str, np.ndarray],
    z_m,
    traced_m,
    half_width_m: float,
    scorecards: list[dict],
    regime_number: float,
    definition: str = TRACED_EQUIVALENT.name,
) -> Closure:
    """The closure test (module docstring).

    Parameters
    ----------
    estimates_m : method -> (n,) its FCB from the residence times at the levels [m]
    z_m : (n,) the levels [m], level ``k`` (1-based) at ``z_m[k - 1]``
    traced_m : (n,) the traced FCB at those levels [m] (NaN where none)
    half_width_m : the thesis silo's axis-to-wall distance, R [m]
    scorecards : the DEM scorecards around the thesis (:func:`level_errors`)
    regime_number : the thesis's regime number [-]
    definition : the DEM truth the correction is learnt against

    Returns
    -------
    Closure
    """
    errors, sources = level_errors(scorecards, regime_number, definition)
    z = np.asarray(z_m, float)
    traced = np.asarray(traced_m, float)
    out = {}
    for m, raw in estimates_m.items():
        if m not in errors:
            continue
        raw = np.abs(np.asarray(raw, float))
        le = [errors[m].get(k + 1) for k in range(len(z))]
        mean, lo, hi = (
            np.array([getattr(e, a) if e is not None else np.nan for e in le]) * half_width_m
            for a in ("mean", "lo", "hi")
        )
        corrected = raw - mean
        lo_m, hi_m = raw - hi, raw - lo
        keep = np.isfinite(traced)
        out[m] = ClosureMethod(
            z_m=z[keep],
            traced_m=traced[keep],
            raw_m=raw[keep],
            corrected_m=corrected[keep],
            lo_m=lo_m[keep],
            hi_m=hi_m[keep],
            covered=((lo_m <= traced) & (traced <= hi_m))[keep],
            rms_raw_m=_rms(raw[keep], traced[keep]),
            rms_corrected_m=_rms(corrected[keep], traced[keep]),
        )
    return Closure(regime_number, sources, out)
