"""The scoreboard over repeats (SPEC section 8): means and spreads of the runs' scores
(:class:`analysis.validation.records.RunScore` each), the intervals' coverage pooled over
levels, sides and repeats, and the per-level errors.

Every result is a dataclass; its JSON (:func:`silo_io.mcap_contract.jsonable`) is the
scorecard's ``aggregate`` entry, which ``docs/validation.md``'s tables read back.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from analysis.validation.records import FcbError, RunScore


@dataclass(frozen=True)
class Stats:
    """``mean``, sample ``sd`` and ``n`` of the finite values of one quantity over repeats
    (NaN where too few), in the quantity's unit."""

    mean: float
    sd: float
    n: int

    @classmethod
    def from_dict(cls, d: dict | None) -> Stats:
        """From the scorecard JSON.

        Parameters
        ----------
        d : ``{"mean", "sd", "n"}`` (null for NaN; None or ``{}``: no values)

        Returns
        -------
        Stats
        """
        d = d or {}

        def num(v):
            return math.nan if v is None else float(v)

        return cls(num(d.get("mean")), num(d.get("sd")), int(d.get("n") or 0))


def stats(values) -> Stats:
    """The statistics of the finite values over repeats.

    Parameters
    ----------
    values : the values (None and NaN are left out)

    Returns
    -------
    Stats
    """
    v = np.array([x for x in values if x is not None and np.isfinite(x)], float)
    return Stats(
        mean=float(v.mean()) if len(v) else math.nan,
        sd=float(v.std(ddof=1)) if len(v) > 1 else math.nan,
        n=int(len(v)),
    )


@dataclass(frozen=True)
class PooledCoverage:
    """An interval's coverage pooled over levels, sides and repeats (issue 14 item 4):
    ``covered`` of ``n`` truth values inside it, their ratio ``share`` [-], and the
    interval's name (None if the method states none)."""

    covered: int
    n: int
    share: float
    interval: str | None


def pooled_coverage(runs: list[FcbError]) -> PooledCoverage:
    """An interval's coverage of one method and truth definition, pooled over the runs.

    Parameters
    ----------
    runs : each run's :class:`~analysis.validation.records.FcbError`

    Returns
    -------
    PooledCoverage
    """
    covered, n = sum(r.covered for r in runs), sum(r.covered_n for r in runs)
    return PooledCoverage(
        covered, n, covered / n if n else math.nan, runs[0].interval if runs else None
    )


#: The name of B's stated interval (:func:`analysis.models.kinematic_fit._intervals`).
B_INTERVAL = "least squares, Student's t, 95%"
#: The B estimates with an interval: name -> the ``B_<key>_m`` / ``B_<key>_ci95_m`` fields
#: of :class:`~analysis.validation.records.KinematicScore`.
B_ESTIMATES = (("engineering-model fit", "fit"), ("centre-line method", "centre_line"))


def estimate_coverage(estimates, half_widths, truths, interval: str) -> PooledCoverage:
    """How often ``estimate +- half_width`` holds the truth, pooled over runs (issue 14 item 4:
    one value a run, e.g. B against the simulator's B). A run with a missing estimate, half
    width or truth is not counted.

    Parameters
    ----------
    estimates, half_widths, truths : one value a run (any unit, the same for all three)
    interval : the interval's name

    Returns
    -------
    PooledCoverage
    """
    e, h, t = (
        np.array([math.nan if v is None else v for v in x], float)
        for x in (estimates, half_widths, truths)
    )
    ok = np.isfinite(e) & np.isfinite(h) & np.isfinite(t)
    covered, n = int((np.abs(e - t)[ok] <= h[ok]).sum()), int(ok.sum())
    return PooledCoverage(covered, n, covered / n if n else math.nan, interval)


@dataclass(frozen=True)
class MethodAggregate:
    """One FCB method against one truth definition over the repeats: the :class:`Stats` of
    its RMS error [particle diameters] and [half widths], bias [d], share answered [-] and
    interval width [d], and its interval's pooled coverage."""

    rms_d: Stats
    rms_half_width: Stats
    bias_d: Stats
    answered: Stats
    interval_width_d: Stats
    coverage: PooledCoverage


@dataclass(frozen=True)
class LevelErrors:
    """One FCB method's error at each level and side against one truth definition, over the
    repeats: ``z_m`` [m] and ``side`` of each entry, the error's ``mean_d`` and ``sd_d``
    [particle diameters] and ``mean_half_width`` [half widths], and ``n`` runs answering."""

    z_m: np.ndarray
    side: list
    mean_d: np.ndarray
    sd_d: np.ndarray
    mean_half_width: np.ndarray
    n: np.ndarray


@dataclass(frozen=True)
class FanAggregate:
    """The stream-tube fan's edges against one truth definition over the repeats: RMS error
    and interval width [particle diameters], and its interval's pooled coverage."""

    rms_d: Stats
    interval_width_d: Stats
    coverage: PooledCoverage


@dataclass(frozen=True)
class EarlyAggregate:
    """The early-time FCB at one time over the runs that have one: truth definition ->
    :class:`Stats` of its RMS error [particle diameters], and how many runs."""

    rms_d: dict
    runs: int


@dataclass(frozen=True)
class PosteriorAggregate:
    """The Bayesian inversion over the runs scored with it: pooled coverage of the truth B(z)
    rows and of the truth FCB, the :class:`Stats` of the posterior medians (``B0_m`` [m],
    ``B_growth_per_m`` [1/m], ``top_layer_m`` [m], ``discrepancy_s`` [s]) and of the chains'
    acceptance [-], the runs sampled and the runs that failed."""

    B: PooledCoverage
    fcb: PooledCoverage
    B0_m: Stats
    B_growth_per_m: Stats
    top_layer_m: Stats
    discrepancy_s: Stats
    acceptance: Stats
    runs: int
    errors: int


@dataclass(frozen=True)
class Aggregate:
    """Means and spreads over the repeats of every headline score (:func:`aggregate`).

    Attributes
    ----------
    fcb : method -> truth definition -> :class:`MethodAggregate`
    fcb_per_level : method -> truth definition -> :class:`LevelErrors`
    dilation_error, dilation_truth, dilation_inferred : :class:`Stats` of psi [-]
    B_truth_m, B_fit_m, B_centre_line_m : :class:`Stats` of B [m]
    B_fit_rel_error, B_centre_line_rel_error : of ``B / B_truth - 1`` [-]
    rms_s, rms_share : of the engineering model's residence-time RMS [s], [-]
    inverse_fcb : truth definition -> :class:`FanAggregate` (None: no run's fan fitted)
    inverse_speed_rel_rms, inverse_speed_rel_rms_core : of the fan's speed error [-]
    inverse_degenerate_runs : runs whose fan is degenerate
    posterior : :class:`PosteriorAggregate` (None: not sampled)
    inverse_early : share label -> :class:`EarlyAggregate`
    B_coverage : ``"engineering-model fit"``, ``"centre-line method"`` -> the
        :class:`PooledCoverage` of its B interval over the runs (:func:`estimate_coverage`)
    """

    fcb: dict
    fcb_per_level: dict
    dilation_error: Stats
    dilation_truth: Stats
    dilation_inferred: Stats
    B_truth_m: Stats
    B_fit_m: Stats
    B_centre_line_m: Stats
    B_fit_rel_error: Stats
    B_centre_line_rel_error: Stats
    rms_s: Stats
    rms_share: Stats
    inverse_fcb: dict | None = None
    inverse_speed_rel_rms: Stats | None = None
    inverse_speed_rel_rms_core: Stats | None = None
    inverse_degenerate_runs: int = 0
    posterior: PosteriorAggregate | None = None
    inverse_early: dict = field(default_factory=dict)
    B_coverage: dict = field(default_factory=dict)


#: The :class:`KinematicScore` fields :func:`aggregate` averages.
KINEMATIC_KEYS = (
    "B_truth_m",
    "B_fit_m",
    "B_centre_line_m",
    "B_fit_rel_error",
    "B_centre_line_rel_error",
    "rms_s",
    "rms_share",
)


def method_aggregate(runs: list[FcbError]) -> MethodAggregate:
    """One method against one truth definition over the runs.

    Parameters
    ----------
    runs : each run's :class:`~analysis.validation.records.FcbError`

    Returns
    -------
    MethodAggregate
    """

    def st(name):
        return stats([getattr(r, name) for r in runs])

    return MethodAggregate(
        rms_d=st("rms_d"),
        rms_half_width=st("rms_half_width"),
        bias_d=st("bias_d"),
        answered=st("answered"),
        interval_width_d=st("interval_width_d"),
        coverage=pooled_coverage(runs),
    )


def aggregate(scores: list[RunScore]) -> Aggregate:
    """Means and spreads over repeats of the headline numbers.

    Parameters
    ----------
    scores : each run's :class:`~analysis.validation.records.RunScore` (the standard template)

    Returns
    -------
    Aggregate
    """
    methods = list(scores[0].fcb.methods)
    fcb = {
        m: {
            defn: method_aggregate([s.fcb.methods[m][defn] for s in scores if m in s.fcb.methods])
            for defn in scores[0].fcb.methods[m]
        }
        for m in methods
    }
    dil = [s.dilation for s in scores]
    return Aggregate(
        fcb=fcb,
        fcb_per_level=per_level(scores, methods),
        dilation_error=stats([x.error for x in dil]),
        dilation_truth=stats([x.truth for x in dil]),
        dilation_inferred=stats([x.inferred for x in dil]),
        **{k: stats([getattr(s.kinematic, k) for s in scores]) for k in KINEMATIC_KEYS},
        **_inverse_aggregate([s.inverse for s in scores if s.inverse.error is None]),
        posterior=_posterior_aggregate(scores),
        inverse_early=_early_aggregate([s.inverse_early for s in scores]),
        B_coverage=_B_coverage([s.kinematic for s in scores]),
    )


def _B_coverage(kin: list) -> dict:
    """The B intervals' coverage of the simulator's B over the runs (:attr:`Aggregate.B_coverage`)."""
    truth = [k.B_truth_m for k in kin]
    return {
        name: estimate_coverage(
            [getattr(k, f"B_{key}_m") for k in kin],
            [getattr(k, f"B_{key}_ci95_m") for k in kin],
            truth,
            B_INTERVAL,
        )
        for name, key in B_ESTIMATES
    }


def _inverse_aggregate(inv: list) -> dict:
    """The fan's fields of :class:`Aggregate` (none if no run's fan was fitted)."""
    if not inv:
        return {}
    return {
        "inverse_fcb": {
            defn: FanAggregate(
                rms_d=stats([i.fcb[defn].rms_d for i in inv]),
                interval_width_d=stats([i.fcb[defn].interval_width_d for i in inv]),
                coverage=pooled_coverage([i.fcb[defn] for i in inv]),
            )
            for defn in inv[0].fcb
        },
        "inverse_speed_rel_rms": stats([i.speed_rel_rms for i in inv]),
        "inverse_speed_rel_rms_core": stats([i.speed_rel_rms_core for i in inv]),
        "inverse_degenerate_runs": sum(bool(i.degenerate) for i in inv),
    }


def _posterior_aggregate(scores: list[RunScore]) -> PosteriorAggregate | None:
    """The posterior's coverage and medians over the runs it sampled (None: none asked)."""
    asked = [s.posterior for s in scores if s.posterior is not None]
    post = [p for p in asked if p.error is None]
    if not post:
        return None

    def pooled(covered, n):
        c, k = sum(covered), sum(n)
        return PooledCoverage(c, k, c / k if k else math.nan, "posterior 90 %")

    def medians(name):
        return stats([getattr(p, name).median for p in post])

    return PosteriorAggregate(
        B=pooled([p.B_covered for p in post], [p.B_n for p in post]),
        fcb=pooled([p.fcb_covered for p in post], [p.fcb_n for p in post]),
        B0_m=medians("B0_m"),
        B_growth_per_m=medians("B_growth_per_m"),
        top_layer_m=medians("top_layer_m"),
        discrepancy_s=medians("discrepancy_s"),
        acceptance=stats([p.acceptance for p in post]),
        runs=len(post),
        errors=len(asked) - len(post),
    )


def _early_aggregate(early: list) -> dict:
    """Share label -> :class:`EarlyAggregate` over the runs with an early-time FCB there."""
    out = {}
    labels = list(early[0].at) if early else []
    for key in labels:
        ok = [e.at[key] for e in early if key in e.at and e.at[key].error is None]
        if ok:
            out[key] = EarlyAggregate(
                rms_d={defn: stats([o.fcb[defn].rms_d for o in ok]) for defn in ok[0].fcb},
                runs=len(ok),
            )
    return out


def per_level(scores: list[RunScore], methods: list[str]) -> dict[str, dict[str, LevelErrors]]:
    """Each FCB method's error at each level and side against each truth definition, mean and
    standard deviation over the repeats.

    Parameters
    ----------
    scores : each run's :class:`~analysis.validation.records.RunScore`
    methods : the methods to include

    Returns
    -------
    dict
        method -> definition -> :class:`LevelErrors`
    """
    d, half = scores[0].fcb.diameter_m, scores[0].fcb.half_width_m
    out: dict = {}
    for m in methods:
        out[m] = {}
        for defn in scores[0].fcb.methods[m]:
            runs = [s.fcb.methods[m][defn] for s in scores if m in s.fcb.methods]
            # the union of (side, level height) over the runs: a run may lack a level
            keys = sorted({(sd, round(float(z), 9)) for r in runs for sd, z in zip(r.side, r.z_m)})
            E = np.full((len(runs), len(keys)), np.nan)
            col = {k: j for j, k in enumerate(keys)}
            for i, r in enumerate(runs):
                for sd, z, e in zip(r.side, r.z_m, r.error_m):
                    E[i, col[(sd, round(float(z), 9))]] = e
            n = np.sum(np.isfinite(E), axis=0)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # levels no run answered
                mean = np.nanmean(E, axis=0)
                sd = np.where(n > 1, np.nanstd(E, axis=0, ddof=1), np.nan)
            out[m][defn] = LevelErrors(
                z_m=np.array([k[1] for k in keys]),
                side=[k[0] for k in keys],
                mean_d=mean / d,
                sd_d=sd / d,
                mean_half_width=mean / half,
                n=n,
            )
    return out
