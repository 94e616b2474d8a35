"""What each FCB method estimates: its error against the truth at every threshold of the sweep
(:mod:`silo_io.fcb_definitions`), and its implied threshold.

A method's FCB is an offset per level and side. The truth FCB at a sweep of thresholds is a
family of contours, narrower the higher the threshold. The **implied threshold** of one
estimate is the threshold whose contour passes through it: the truth at that level and side,
as a function of the threshold's logarithm, interpolated to the estimate (each kind of the
sweep on its own: shares of the axis speed, shares of the mean downward speed, absolute
speeds). An estimate wider than the
lowest threshold's contour is *below* the sweep, one narrower than the highest's *above* it;
both are kept, as the ends of the distribution, so the median and the interval are over
every point that has an estimate and a truth. The implied threshold of a method is the median
over levels, sides and repeats, with the 5-95 % range of those points as its interval: the
threshold whose contour the method tracks without bias, a statement that does not depend on
which truth one calls "the" FCB.

Errors against each definition are ``|estimate| - |truth|`` [particle diameters] as in the
headline scores (:func:`analysis.validation.fcb_scores.fcb_errors`), pooled over the runs.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from silo_io.fcb_definitions import TRACED_EQUIVALENT, of_kind, parse

#: The kinds whose implied threshold is given (``moved@W`` is close to ``absolute_speed@1/W``).
IMPLIED_KINDS = ("relative_speed", "mean_speed", "absolute_speed")
#: The interval's probability [-].
LEVEL = 0.9


@dataclass(frozen=True)
class MethodPoints:
    """One method's FCB on one run, as the threshold scores read it.

    Attributes
    ----------
    estimate_m : (n,) ``|estimate|`` per level and side [m] (NaN: no answer)
    z_m : (n,) the levels' heights [m]
    side : (n,) ``"left"`` or ``"right"``
    """

    estimate_m: np.ndarray
    z_m: np.ndarray
    side: list


def method_points(run) -> dict[str, MethodPoints]:
    """Every FCB method's estimates on one run: the FCB methods' and the stream-tube fan's edge.

    Parameters
    ----------
    run : a :class:`~analysis.validation.records.RunScore` (or anything with ``fcb`` and
        ``inverse`` of that form)

    Returns
    -------
    dict
        method name -> :class:`MethodPoints`
    """
    out = {}
    sources = dict(run.fcb.methods)
    if getattr(run, "inverse", None) is not None and run.inverse.fcb:
        sources["fan edge"] = run.inverse.fcb
    for name, by_truth in sources.items():
        if not by_truth:
            continue
        e = next(iter(by_truth.values()))
        out[name] = MethodPoints(
            np.asarray(e.estimate_m, float), np.asarray(e.z_m, float), list(e.side)
        )
    return out


def _truth_of(points: MethodPoints, sweep_truth: dict, z_levels: np.ndarray, name: str):
    """The sweep truth ``name`` at each of the points' (level, side) [m, unsigned]."""
    sides = sweep_truth[name]
    out = np.full(len(points.estimate_m), np.nan)
    for k, (z, s) in enumerate(zip(points.z_m, points.side)):
        i = np.nonzero(np.isclose(z_levels, z))[0]
        if len(i):
            out[k] = abs(float(np.asarray(sides[s], float)[i[0]]))
    return out


@dataclass(frozen=True)
class RunThresholds:
    """One method on one run against the sweep.

    Attributes
    ----------
    error_m : definition name -> (n,) ``|estimate| - |truth|`` [m]
    implied : kind -> (n,) implied threshold per point (0: below the sweep, inf: above it,
        NaN: no estimate or no truth)
    """

    error_m: dict
    implied: dict


def run_thresholds(points: MethodPoints, sweep_truth: dict, z_levels_m) -> RunThresholds:
    """One method's errors against every definition of the sweep and each point's implied
    threshold (module docstring).

    Parameters
    ----------
    points : the method's estimates
    sweep_truth : definition name -> ``{"left", "right"}`` offsets at the run's levels [m]
        (:func:`analysis.validation.truth_extract.fcb_sweep_at_levels`)
    z_levels_m : the run's level heights [m]

    Returns
    -------
    RunThresholds
    """
    z_levels = np.asarray(z_levels_m, float)
    est = np.asarray(points.estimate_m, float)
    truths = {n: _truth_of(points, sweep_truth, z_levels, n) for n in sweep_truth}
    errors = {n: est - t for n, t in truths.items()}
    implied = {}
    for kind in IMPLIED_KINDS:
        defs = [d for d in of_kind(kind) if d.name in truths]
        if len(defs) < 2:
            continue
        log_thr = np.log([d.value for d in defs])
        curves = np.array([truths[d.name] for d in defs])  # (k, n), narrowing with threshold
        implied[kind] = np.array(
            [_implied_one(est[j], curves[:, j], log_thr) for j in range(len(est))]
        )
    return RunThresholds(errors, implied)


def _implied_one(estimate: float, truth: np.ndarray, log_thr: np.ndarray) -> float:
    ok = np.isfinite(truth)
    if not math.isfinite(estimate) or ok.sum() < 2:
        return math.nan
    t, lt = truth[ok], log_thr[ok]
    if estimate >= t[0]:
        return 0.0  # wider than the lowest threshold's contour
    if estimate <= t[-1]:
        return math.inf  # narrower than the highest's
    # the contour narrows with the threshold, but not strictly (half-cell steps): the first
    # crossing going up the thresholds
    k = int(np.nonzero(t <= estimate)[0][0])
    if t[k - 1] == t[k]:
        return float(np.exp(lt[k]))
    frac = (t[k - 1] - estimate) / (t[k - 1] - t[k])
    return float(np.exp(lt[k - 1] + frac * (lt[k] - lt[k - 1])))


@dataclass(frozen=True)
class ImpliedThreshold:
    """A method's implied threshold of one kind over levels, sides and repeats.

    Attributes
    ----------
    kind : ``relative_speed`` [share of the axis speed], ``mean_speed`` [share of the mean
        downward speed] or ``absolute_speed`` [d/s]
    median, lo, hi : the median and the 5-95 % range of the points [kind's unit]; 0 or inf
        where that quantile lies below or above the sweep
    n : points with an estimate and a truth
    below, above : of them, below and above the sweep
    """

    kind: str
    median: float
    lo: float
    hi: float
    n: int
    below: int
    above: int


def implied_summary(kind: str, values) -> ImpliedThreshold:
    """The median and interval of the points' implied thresholds (NaN dropped; the censored
    ends kept as 0 and inf, so they move the quantiles as the ranks say).

    Parameters
    ----------
    kind : the sweep's kind
    values : implied thresholds, pooled over levels, sides and repeats

    Returns
    -------
    ImpliedThreshold
    """
    v = np.asarray(values, float)
    v = v[~np.isnan(v)]
    if not len(v):
        return ImpliedThreshold(kind, math.nan, math.nan, math.nan, 0, 0, 0)
    # quantiles of ranks: "lower"/"higher" keep 0 and inf meaningful (no interpolation
    # between a finite value and an infinite one)
    q = lambda p, how: float(np.quantile(v, p, method=how))  # noqa: E731
    return ImpliedThreshold(
        kind,
        median=q(0.5, "median_unbiased") if np.isfinite(v).all() else q(0.5, "nearest"),
        lo=q((1 - LEVEL) / 2, "lower"),
        hi=q((1 + LEVEL) / 2, "higher"),
        n=len(v),
        below=int(np.sum(v == 0)),
        above=int(np.sum(np.isinf(v))),
    )


@dataclass(frozen=True)
class DefinitionError:
    """A method's error against one definition, pooled over levels, sides and repeats.

    Attributes
    ----------
    bias_d, rms_d : mean and RMS of ``|estimate| - |truth|`` [particle diameters]
    n : points with both
    """

    bias_d: float
    rms_d: float
    n: int


@dataclass(frozen=True)
class MethodThresholds:
    """One method over a scenario's repeats: its error against every definition of the sweep
    and its implied threshold of each kind.

    Attributes
    ----------
    errors : definition name -> :class:`DefinitionError`
    implied : kind -> :class:`ImpliedThreshold`
    by_level : definition name -> level number (1-based, by height within the run: the thesis
        template's level numbers) -> every error against that truth at that level, sides and
        repeats pooled [half widths], for the correction of the thesis's estimates
        (:mod:`analysis.thesis.closure`)
    traced_by_run : per repeat, ``(bias, RMS)`` against the traced-equivalent truth
        [particle diameters], for the spread over repeats
    """

    errors: dict = field(default_factory=dict)
    implied: dict = field(default_factory=dict)
    by_level: dict = field(default_factory=dict)
    traced_by_run: list = field(default_factory=list)


def scenario_thresholds(runs) -> dict[str, MethodThresholds]:
    """Every method's threshold scores over a scenario's repeats (module docstring).

    Parameters
    ----------
    runs : the repeats' :class:`~analysis.validation.records.RunScore` (those whose log had no
        sweep, ``fcb.sweep_truth`` empty, are left out)

    Returns
    -------
    dict
        method name -> :class:`MethodThresholds` (empty when no run has the sweep)
    """
    errs: dict = {}
    implied: dict = {}
    by_level: dict = {}
    by_run: dict = {}
    for run in runs:
        sweep = getattr(run.fcb, "sweep_truth", None)
        if not sweep:
            continue
        levels = np.unique(np.asarray(run.fcb.z_m, float))
        for name, pts in method_points(run).items():
            r = run_thresholds(pts, sweep, run.fcb.z_m)
            d = run.fcb.diameter_m
            for defn, e in r.error_m.items():
                errs.setdefault(name, {}).setdefault(defn, []).append(e / d)
            for kind, v in r.implied.items():
                implied.setdefault(name, {}).setdefault(kind, []).append(v)
            level_of = np.searchsorted(levels, np.asarray(pts.z_m, float) - 1e-9) + 1
            for defn, e in r.error_m.items():
                per = by_level.setdefault(name, {}).setdefault(defn, {})
                for k, ek in zip(level_of, e / run.fcb.half_width_m):
                    if np.isfinite(ek):
                        per.setdefault(int(k), []).append(float(ek))
            traced = r.error_m.get(TRACED_EQUIVALENT.name)
            fin = traced[np.isfinite(traced)] / d if traced is not None else []
            if len(fin):
                by_run.setdefault(name, []).append(
                    (float(np.mean(fin)), float(np.sqrt(np.mean(fin**2))))
                )
    out = {}
    for name in errs:
        errors = {}
        for defn, parts in errs[name].items():
            e = np.concatenate(parts)
            e = e[np.isfinite(e)]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                errors[defn] = DefinitionError(
                    float(np.mean(e)) if len(e) else math.nan,
                    float(np.sqrt(np.mean(e**2))) if len(e) else math.nan,
                    len(e),
                )
        out[name] = MethodThresholds(
            errors,
            {k: implied_summary(k, np.concatenate(v)) for k, v in implied.get(name, {}).items()},
            {k: dict(sorted(v.items())) for k, v in by_level.get(name, {}).items()},
            by_run.get(name, []),
        )
    return out


def traced_error(thresholds: MethodThresholds) -> DefinitionError | None:
    """The method's error against the traced-equivalent truth
    (:data:`silo_io.fcb_definitions.TRACED_EQUIVALENT`), None if the runs lack it.

    Parameters
    ----------
    thresholds : the method's threshold scores

    Returns
    -------
    DefinitionError or None
    """
    return thresholds.errors.get(TRACED_EQUIVALENT.name)


def label(name: str) -> str:
    """A sweep definition's reader's label (``moved@2.5`` -> ``moved 1 d in 2.5 s``).

    Parameters
    ----------
    name : the definition's name

    Returns
    -------
    str
    """
    return parse(name).label
