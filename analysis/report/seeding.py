"""The scorecard's adaptive-seeding section (issue 14 item 5), rendered from a
:class:`~analysis.validation.seeding.SeedingComparison` alone."""

from __future__ import annotations

import math

from analysis.report.tools import Report, fmt, mean_sd
from analysis.validation.seeding import SeedingComparison, TemplateScore
from silo_io.mcap_contract import FCB_DEFINITIONS

DEFINITIONS = FCB_DEFINITIONS

#: The gain issue 14 item 5 asks of adaptive seeding (jump rule and inverted V).
SEEDING_TARGET = 0.25


def render_seeding(rep: Report, c: SeedingComparison) -> None:
    """The adaptive-seeding section from a :class:`SeedingComparison` alone (every number in its
    text and table is read from ``c``).

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    c : the comparison
    """
    factors = sorted(c.dense)
    rotated = max((len(v) for v in c.pilot_gain.values()), default=1) > 1
    rep.section(
        "Adaptive seeding",
        "Run 1 is the pilot: its inverted-V FCB and that FCB's 90 % bootstrap interval place "
        "the same number of markers a level, spread over the interval "
        "(`silo/validation.py: adaptive_points`). The other "
        f"{c.runs} run(s) are read again at those points"
        + (
            " and on uniform templates "
            + " and ".join(f"{f}x" for f in factors)
            + " as dense as the standard one (`dense_points`): the largest gain of a dense "
            "template bounds what any placement of the markers could gain "
            "(`analysis/validation/seeding.py`)"
            if factors
            else ""
        )
        + (
            ". Then every other run is the pilot in turn, read on the rest: the last column "
            "is the gain over every (pilot, other run) pair, with each pilot's own gain (run 1 "
            "first) in brackets"
            if rotated
            else ""
        )
        + ". RMS errors [d] on the same runs:",
    )
    rows = []
    for m in c.adaptive:
        for defn in DEFINITIONS:
            std, ad = c.standard.get(m, {}).get(defn), c.adaptive[m][defn]
            key = f"{m} / {defn}"
            rows.append(
                [m, defn]
                + (
                    [mean_sd(std.rms_d, ".1f"), mean_sd(std.answered, ".2f")]
                    if std is not None
                    else ["-", "-"]
                )
                + [mean_sd(ad.rms_d, ".1f"), mean_sd(ad.answered, ".2f")]
                + [_pct(c.gain[key]) + ("" if c.comparable.get(key, True) else " (fewer answers)")]
                + [_dense_cell(c.dense[f].get(m, {}).get(defn)) for f in factors]
                + ([_pct(c.bound[key])] if factors else [])
                + ([_every_pilot_cell(c, key)] if rotated else [])
            )
    rep.table(
        ["method", "truth", "standard [d]", "answered", "adaptive [d]", "answered", "gain"]
        + [f"{f}x markers [d] (answered)" for f in factors]
        + (["bound"] if factors else [])
        + (["gain, each run the pilot"] if rotated else []),
        rows,
    )
    rep.md += [_seeding_verdict(c), ""]


def _pct(share: float) -> str:
    """``+12 %`` of a share; ``-`` where there is none."""
    return fmt(100 * share, "+.0f") + " %" if math.isfinite(share) else "-"


def _every_pilot_cell(c: SeedingComparison, key: str) -> str:
    """``+3 % (+8, -5, -2)``: the gain over every (pilot, other run) pair and each pilot's;
    ``-`` for a method not read on every pilot's template (the CoV peak)."""
    if key not in c.gain_all:
        return "-"
    each = ", ".join(fmt(100 * g, "+.0f") if math.isfinite(g) else "-" for g in c.pilot_gain[key])
    flag = "" if c.comparable_all.get(key, True) else ", fewer answers"
    return f"{_pct(c.gain_all[key])} ({each}{flag})"


def _dense_cell(st: TemplateScore | None) -> str:
    """``RMS (answered)`` on a dense template; ``-`` for a method not scored there (the CoV
    peak needs the pooled repeats)."""
    return f"{mean_sd(st.rms_d, '.1f')} ({mean_sd(st.answered, '.2f')})" if st else "-"


def _seeding_verdict(c: SeedingComparison) -> str:
    """One paragraph on the gains against the target, its numbers read from ``c``."""
    pairs = [k for k in c.gain if k.split(" / ")[0] in ("jump rule", "inverted V")]
    met = [k for k in pairs if c.gain[k] >= SEEDING_TARGET and c.comparable.get(k, True)]
    fewer = [k for k in pairs if not c.comparable.get(k, True)]
    target = f"{100 * SEEDING_TARGET:.0f} %"
    text = (
        f"The adaptive template reduces the error by at least {target}, answering as many "
        f"level-sides as the standard one, in {len(met)} of the {len(pairs)} jump-rule and "
        f"inverted-V cases"
        + (f" ({len(fewer)} answer fewer: their gain is not comparable)" if fewer else "")
    )
    finite = [k for k in pairs if math.isfinite(c.bound.get(k, math.nan))]
    if finite:
        low = [k for k in finite if c.bound[k] < SEEDING_TARGET]
        lo, hi = (fmt(100 * f(c.bound[k] for k in finite), "+.0f") for f in (min, max))
        text += (
            f"; in {len(low)} of the {len(finite)} with a dense template that answers as "
            f"often, even more markers everywhere gain less than {target} (bound {lo} to "
            f"{hi} %): there the error is the method's bias, not the template's resolution"
        )
    text += _rotation_verdict(c, pairs)
    return (
        text + ". An RMS over few answered levels is not comparable with one over all of "
        "them: read each gain with its 'answered' columns (denser markers leave the jump rule "
        "without a jump of a third of the discharge between neighbours)."
    )


def _rotation_verdict(c: SeedingComparison, pairs: list) -> str:
    """The sentence on the gains with each run the pilot in turn ('' with one pilot)."""
    rot = [k for k in pairs if k in c.gain_all and len(c.pilot_gain.get(k, [])) > 1]
    if not rot:
        return ""
    met = [k for k in rot if c.gain_all[k] >= SEEDING_TARGET and c.comparable_all.get(k, True)]
    fewer = [k for k in rot if not c.comparable_all.get(k, True)]
    each = [g for k in rot for g in c.pilot_gain[k] if math.isfinite(g)]
    span = (
        f"; one pilot's gain ranges from {fmt(100 * min(each), '+.0f')} to "
        f"{fmt(100 * max(each), '+.0f')} %"
        if each
        else ""
    )
    return (
        f". With each of the {len(c.pilot_gain[rot[0]])} runs the pilot in turn, the gain over "
        f"every pair reaches {100 * SEEDING_TARGET:.0f} % in {len(met)} of the {len(rot)} "
        f"cases" + (f" ({len(fewer)} answer fewer)" if fewer else "") + span
    )
