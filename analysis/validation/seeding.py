"""Adaptive seeding scored (issue 14 item 5): the adaptive template against the standard one,
and the bound a denser template sets on what any placement could gain.

The validation (``silo/validation.py``) reads the runs after the pilot three ways: on the
standard template, on the adaptive one (the pilot's FCB interval, the same marker count a
level) and on uniform templates 2 and 4 times as dense as the standard one. This module turns
their FCB scores into one result, :class:`SeedingComparison`; the report renders it.

**The bound.** A template can only change where an FCB method looks, not the method: if a
method's RMS error does not fall when every gap holds one or three more markers, its error is
not a matter of resolution but of bias (where the method puts the boundary against where
the truth has it), and no placement of the same number of markers removes a bias. So the
largest gain over the dense templates, ``1 - min_f RMS_f / RMS_standard``, is reported beside
the adaptive gain as the gain a better placement could hope for. Only templates that answer
at least :data:`ANSWERED_SHARE` of the level-sides the standard one answers count, for the
bound and for a gain to meet the target: an RMS over fewer levels is not comparable. It is
a measured bound, not a proof: a design could in principle beat a uniform grid of more
markers, but only by knowing where the boundary is. The jump rule is a special case: its threshold (a third of the
discharge time between neighbours) needs neighbours far enough apart to straddle a gradual
transition whole, so denser templates leave it without an answer at more levels; its RMS is
then over fewer levels, and such a template gives it no bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from analysis.validation.ensemble import Stats, stats
from analysis.validation.records import AdaptiveScores, FcbScores, RunScore
from silo_io.mcap_contract import FCB_DEFINITIONS

DEFINITIONS = FCB_DEFINITIONS  # the truth definitions of the MCAP contract


@dataclass(frozen=True)
class TemplateScore:
    """One FCB method against one truth definition on one template, over the runs: the
    :class:`~analysis.validation.ensemble.Stats` of its RMS error [particle diameters] and of
    the share of level-sides it answered [-]."""

    rms_d: Stats
    answered: Stats


def _template_stats(fcb_scores: list[FcbScores], methods=None) -> dict:
    """method -> truth definition -> :class:`TemplateScore` over the runs' FCB scores (the
    first run's methods, or ``methods``)."""
    return {
        m: {
            defn: TemplateScore(
                rms_d=stats([s.methods[m][defn].rms_d for s in fcb_scores]),
                answered=stats([s.methods[m][defn].answered for s in fcb_scores]),
            )
            for defn in DEFINITIONS
        }
        for m in (fcb_scores[0].methods if methods is None else methods)
    }


#: The least share of the standard template's answered level-sides a template must answer
#: for their RMS errors to be compared (an RMS over fewer levels is not).
ANSWERED_SHARE = 0.9


def _answers_as_often(st: TemplateScore, ref: TemplateScore | None) -> bool:
    """Whether a template answered (nearly) as many level-sides as the standard one did."""
    if ref is None:
        return False
    a, r = st.answered.mean, ref.answered.mean
    return math.isfinite(a) and math.isfinite(r) and a >= ANSWERED_SHARE * r


def _gain(st: TemplateScore, ref: TemplateScore | None) -> float:
    """``1 - RMS / RMS_ref`` of two templates' mean RMS errors (NaN where either is missing)."""
    if ref is None:
        return math.nan
    a, s = st.rms_d.mean, ref.rms_d.mean
    return 1 - a / s if math.isfinite(a) and math.isfinite(s) and s else math.nan


@dataclass(frozen=True)
class SeedingComparison:
    """The FCB methods on the standard, adaptive and dense templates, on the same runs.

    Attributes
    ----------
    points_z_m, points_offset_m : the adaptive template's markers: heights [m] and offsets
        from the outlet axis [m]
    standard, adaptive : method -> truth definition -> :class:`TemplateScore` (mean and sd
        over the runs of the RMS error [particle diameters] and of the share answered)
    dense : density factor -> the same, on :func:`silo.validation.dense_points`' templates
    gain : ``"method / truth"`` -> ``1 - adaptive RMS / standard RMS`` (positive: better)
    bound : ``"method / truth"`` -> the largest gain of a dense template that answers as
        often as the standard one (module docstring; NaN if none does)
    comparable : ``"method / truth"`` -> whether the adaptive template answered as many
        level-sides as the standard one (at least :data:`ANSWERED_SHARE` of them), so its
        gain means what it says
    runs : how many runs the comparison is over (all but the pilot)
    pilot_gain : ``"method / truth"`` -> the gain with each run the pilot in turn (run 1
        first: ``gain``), each against the standard template on the runs it was read on
    gain_all : ``"method / truth"`` -> the gain from the means over every (pilot, other run)
        pair (``gain`` when only run 1 was a pilot)
    comparable_all : ``"method / truth"`` -> ``comparable`` over those pairs
    """

    points_z_m: list
    points_offset_m: list
    standard: dict
    adaptive: dict
    dense: dict
    gain: dict
    bound: dict
    comparable: dict
    runs: int
    pilot_gain: dict = field(default_factory=dict)
    gain_all: dict = field(default_factory=dict)
    comparable_all: dict = field(default_factory=dict)


def compare_seeding(standard_scores: list[RunScore], adaptive: AdaptiveScores) -> SeedingComparison:
    """The comparison of :class:`SeedingComparison` from the validation's scores.

    Parameters
    ----------
    standard_scores : every run's scores on the standard template (the pilot first); the
        comparison uses the runs after the pilot, the ones the adaptive template was read on
        (the pilot's own if it is the only run)
    adaptive : the runs after the pilot on the adaptive and dense templates (and, in its
        ``rotated``, the other pilots' templates)

    Returns
    -------
    SeedingComparison
    """
    rest = standard_scores[1:] or standard_scores
    std = _template_stats([s.fcb for s in rest])
    ad = _template_stats([a.fcb for a in adaptive.scores])
    dense = {int(f): _template_stats([a.fcb for a in runs]) for f, runs in adaptive.dense.items()}
    gain, bound, comparable = {}, {}, {}
    for m in ad:
        for defn in DEFINITIONS:
            key = f"{m} / {defn}"
            ref = std.get(m, {}).get(defn)
            gain[key] = _gain(ad[m][defn], ref)
            comparable[key] = _answers_as_often(ad[m][defn], ref)
            g = [
                _gain(v[m][defn], ref)
                for v in dense.values()
                if m in v and _answers_as_often(v[m][defn], ref)
            ]
            g = [x for x in g if math.isfinite(x)]
            bound[key] = max(g) if g else math.nan
    pilot_gain, gain_all, comparable_all = _every_pilot(standard_scores, adaptive, gain, comparable)
    return SeedingComparison(
        points_z_m=[float(v) for v in adaptive.points[0]],
        points_offset_m=[float(v) for v in adaptive.points[1]],
        standard={m: std[m] for m in ad if m in std},
        adaptive=ad,
        dense=dense,
        gain=gain,
        bound=bound,
        comparable=comparable,
        runs=len(adaptive.scores),
        pilot_gain=pilot_gain,
        gain_all=gain_all,
        comparable_all=comparable_all,
    )


def _every_pilot(standard_scores, adaptive: AdaptiveScores, gain: dict, comparable: dict):
    """Each pilot's gain (run 1's first: ``gain``), and the gain and comparability over every
    (pilot, other run) pair, each adaptive score against the same run's standard one."""
    if not adaptive.rotated:
        return {k: [v] for k, v in gain.items()}, dict(gain), dict(comparable)
    n = len(standard_scores)
    per_pilot = {1: adaptive.scores} | {int(p): v for p, v in adaptive.rotated.items()}
    # the methods every pilot's template was scored with (the CoV peak needs the pooled
    # repeats of one template: run 1's only)
    methods = [
        m
        for m in adaptive.scores[0].fcb.methods
        if all(m in a.fcb.methods for runs in per_pilot.values() for a in runs)
    ]
    keys = [k for k in gain if k.split(" / ")[0] in methods]
    pairs_std, pairs_ad, pilot_gain = [], [], {k: [] for k in keys}
    for p, runs in sorted(per_pilot.items()):
        others = [standard_scores[i].fcb for i in range(n) if i != p - 1]
        std = _template_stats(others, methods)
        ad = _template_stats([a.fcb for a in runs], methods)
        pairs_std += others
        pairs_ad += [a.fcb for a in runs]
        for key in pilot_gain:
            m, defn = key.split(" / ")
            pilot_gain[key].append(_gain(ad[m][defn], std.get(m, {}).get(defn)))
    std, ad = _template_stats(pairs_std, methods), _template_stats(pairs_ad, methods)
    gain_all, comparable_all = {}, {}
    for key in keys:
        m, defn = key.split(" / ")
        ref = std.get(m, {}).get(defn)
        gain_all[key] = _gain(ad[m][defn], ref)
        comparable_all[key] = _answers_as_often(ad[m][defn], ref)
    return pilot_gain, gain_all, comparable_all
