"""FCB estimates scored against the truth (SPEC section 8): one method's errors and its
interval's coverage at the levels (:func:`fcb_errors`), and the CoV peak of the pooled
repeats, computed once and scored against each run (:func:`pooled_cov_peak`,
:func:`score_cov_peak`). :mod:`analysis.validation.scorecard` scores every method with them.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from analysis.core.tracer_groups import level_heights, on_heights
from analysis.methods.fcb_cov import CovPeakResult, cov_peak
from analysis.methods.intervals import (
    NO_COVERAGE,
    FcbInterval,
    bootstrap_interval,
    coverage,
    fcb_interval,
    on_levels,
)
from analysis.validation.records import FcbError
from analysis.validation.truth_extract import fcb_truth_at_levels
from silo_io.residence_table import ResidenceTable
from silo_io.run_log import RunLog


class BranchEstimates:
    """Per-branch FCB estimates (``fcb_m``: branch -> offsets [m]) for :func:`fcb_errors`, for
    results that are not one of the FCB methods' own (the stream-tube fan, a fitted path)."""

    def __init__(self, fcb_m: dict):
        self.fcb_m = fcb_m


def particle_diameter(log: RunLog) -> float:
    """The scenario's particle diameter, the unit of the FCB errors.

    Parameters
    ----------
    log : a run's log (its resolved scenario's material)

    Returns
    -------
    float
        [m]
    """
    return log.resolved_scenario.material.diameter_m


def _branch_side(name: str) -> str:
    return {"left": "left", "right": "right"}.get(name, "right")


def fcb_errors(
    result,
    truth: dict,
    z: np.ndarray,
    d: float,
    half_width: float,
    interval=None,
    score_interval: bool = True,
) -> dict[str, FcbError]:
    """Errors of one method's result against every truth definition (module docstring), and the
    coverage of its interval.

    Parameters
    ----------
    result : an FCB method's result (``fcb_m``: branch -> (n,) offsets [m])
    truth : truth definition -> branch -> (n,) truth offsets [m] at the heights ``z``
    z : the heights [m]
    d, half_width : the particle diameter and the half width, the errors' units [m]
    interval : the interval to score (default: the one the result states,
        :func:`~analysis.methods.intervals.fcb_interval`)
    score_interval : False: no interval scored (coverage NaN), for templates whose errors
        alone are compared (the adaptive seeding's)

    Returns
    -------
    dict
        truth definition -> :class:`~analysis.validation.records.FcbError`
    """
    if not score_interval:
        interval = None
    elif interval is None:
        interval = fcb_interval(result)
    out = {}
    for defn, sides in truth.items():
        errs, ests, zs, side = [], [], [], []
        for branch, est in result.fcb_m.items():
            tr = sides[_branch_side(branch)]
            errs.append(np.abs(est) - np.abs(tr))
            ests.append(np.abs(est))
            zs.append(np.asarray(z, float))
            side += [_branch_side(branch)] * len(est)
        e = np.concatenate(errs)
        ok = np.isfinite(e)
        rms = float(np.sqrt(np.mean(e[ok] ** 2))) if ok.any() else math.nan
        cov = (
            coverage(interval, {b: sides[_branch_side(b)] for b in result.fcb_m})
            if interval is not None
            else NO_COVERAGE
        )
        out[defn] = FcbError(
            error_m=e,
            estimate_m=np.concatenate(ests),
            z_m=np.concatenate(zs),
            side=side,
            rms_d=rms / d,
            rms_half_width=rms / half_width,
            bias_d=float(np.mean(e[ok])) / d if ok.any() else math.nan,
            answered=float(
                np.mean(np.isfinite(np.concatenate([v for v in result.fcb_m.values()])))
            ),
            interval=interval.how if interval is not None else None,
            covered=cov.covered,
            covered_n=cov.n,
            coverage=cov.coverage,
            interval_width_d=cov.width_m / d,
        )
    return out


def _on_levels(result, z: np.ndarray):
    """A pooled result's FCB on this run's level heights (NaN where the pooled tables have
    no level at that height; a run may lack a level the others have, e.g. an upper level
    that lies above its settled surface). ``fcb_m`` and the band ends are aligned; ``peak_m``
    and ``cov`` stay on the pooled levels."""

    def pick(v):
        return on_heights(v, result.z_m, z)

    return dataclasses.replace(
        result,
        z_m=np.asarray(z, float),
        fcb_m={b: pick(v) for b, v in result.fcb_m.items()},
        band_lo_m={b: pick(v) for b, v in result.band_lo_m.items()},
        band_hi_m={b: pick(v) for b, v in result.band_hi_m.items()},
    )


@dataclasses.dataclass(frozen=True)
class PooledCovPeak:
    """The CoV peak of the pooled repeats and its bootstrap interval: one estimate for every
    run it is scored against (:func:`pooled_cov_peak`).

    Attributes
    ----------
    estimate : the CoV peak's result on the pooled tables' levels
    interval : its 90 % bootstrap interval over markers (None: not computed)
    """

    estimate: CovPeakResult
    interval: FcbInterval | None


def pooled_cov_peak(pooled: ResidenceTable, interval: bool = True) -> PooledCovPeak:
    """The CoV peak of all repeats' experiments with its bootstrap interval, computed once:
    the same for each run it is scored on, so a validation need not redo it per run (3.5-5.3 s
    on the tiny scenario in session 12's task stream, about a quarter of a run's whole
    scoring: issue 14 item 6).

    Parameters
    ----------
    pooled : all repeats' experiments, concatenated
    interval : False: no bootstrap (``interval`` None), for a template whose errors alone
        are compared (the adaptive seeding's; the resamples were a second of its last task on
        the tiny scenario)

    Returns
    -------
    PooledCovPeak
    """
    cov = cov_peak(pooled)
    if not interval:
        return PooledCovPeak(cov, None)
    return PooledCovPeak(cov, bootstrap_interval(cov_peak, pooled, estimate=cov))


def score_cov_peak(
    table: ResidenceTable, log: RunLog, pooled: ResidenceTable | PooledCovPeak
) -> dict[str, FcbError]:
    """The pooled CoV peak's FCB errors against one run's truth, on that run's levels: the
    ``"CoV peak"`` entry of :func:`score_fcb_methods`, alone (a validation scores the other
    methods as each run finishes and this once every run's experiment exists).

    Parameters
    ----------
    table : the run's synthetic experiment (its levels)
    log : its run's log, the truth
    pooled : all repeats' experiments, or their :func:`pooled_cov_peak`

    Returns
    -------
    dict
        truth definition -> :class:`~analysis.validation.records.FcbError`
    """
    _, z = level_heights(table)
    d, half = particle_diameter(log), log.geometry["width_m"] / 2
    return cov_peak_errors(pooled, fcb_truth_at_levels(log, z), z, d, half)


def cov_peak_errors(pooled, truth, z, d: float, half: float) -> dict[str, FcbError]:
    """The CoV peak's errors against one run's truth (:func:`fcb_errors`; its interval scored
    only where ``pooled`` carries one).

    Parameters
    ----------
    pooled : all repeats' experiments (the peak is then computed here) or their
        :func:`pooled_cov_peak`
    truth : the run's truth FCB at the levels (``fcb_truth_at_levels``)
    z : (k,) the levels' heights [m]
    d : particle diameter [m]
    half : the silo's half width [m]

    Returns
    -------
    dict
        truth definition -> :class:`~analysis.validation.records.FcbError`
    """
    if not isinstance(pooled, PooledCovPeak):
        pooled = pooled_cov_peak(pooled)
    cov = _on_levels(pooled.estimate, z)
    if pooled.interval is None:
        return fcb_errors(cov, truth, z, d, half, score_interval=False)
    return fcb_errors(cov, truth, z, d, half, on_levels(pooled.interval, z))
