"""The scorecard's threshold section: each FCB method's error against the truth at every
threshold of the sweep, its implied threshold, and its error against the traced-equivalent
truth first (:mod:`analysis.validation.thresholds`)."""

from __future__ import annotations

import math

import numpy as np

from analysis.report.tools import Report, fmt
from analysis.validation.thresholds import IMPLIED_KINDS, MethodThresholds
from silo_io.fcb_definitions import TRACED_EQUIVALENT, of_kind

_UNIT = {
    "relative_speed": "share of the axis speed",
    "mean_speed": "share of the mean speed",
    "absolute_speed": "d/s",
}


def implied_text(it, with_n: bool = True) -> str:
    """An implied threshold as a table cell: ``median [lo, hi] (n = N)``, ``below`` / ``above``
    where a quantile lies outside the sweep.

    Parameters
    ----------
    it : an :class:`~analysis.validation.thresholds.ImpliedThreshold`, or its scorecard JSON
        (where an infinite quantile is null)
    with_n : also the number of points

    Returns
    -------
    str
        ``-`` where there are no points
    """
    get = it.get if isinstance(it, dict) else (lambda k: getattr(it, k, None))
    if it is None or not get("n"):
        return "-"

    def v(x):
        if x is None or math.isinf(x):  # an infinite quantile is null in the JSON
            return "above"
        return "below" if x == 0 else f"{x:.3g}"

    text = f"{v(get('median'))} [{v(get('lo'))}, {v(get('hi'))}]"
    return f"{text} (n = {get('n')})" if with_n else text


def traced_rows(thresholds: dict[str, MethodThresholds]) -> list[list]:
    """The headline rows against the traced-equivalent truth: method, bias and RMS [d], n.

    Parameters
    ----------
    thresholds : method name -> its threshold scores

    Returns
    -------
    list of rows
    """
    rows = []
    for m, th in thresholds.items():
        e = th.errors.get(TRACED_EQUIVALENT.name)
        if e is None:
            continue
        rows.append([m, fmt(e.rms_d, ".1f"), fmt(e.bias_d, "+.1f"), e.n])
    return rows


def threshold_section(rep: Report, thresholds: dict[str, MethodThresholds]) -> None:
    """The section and its figure (nothing when the runs' logs carry no sweep).

    Parameters
    ----------
    rep : the report being written
    thresholds : method name -> its threshold scores
        (:func:`analysis.validation.thresholds.scenario_thresholds`)
    """
    if not thresholds:
        return
    rep.section(
        "FCB against the traced-equivalent truth",
        f"The truth that matches how the thesis obtained its FCB (Table 3.6: moving solid "
        f"traced by eye through the front wall, §3.4.2): {TRACED_EQUIVALENT.label} "
        f"(`{TRACED_EQUIVALENT.name}`, `docs/thesis_data.md`). RMS and bias of "
        "|estimate| - |truth| over levels, sides and repeats [particle diameters]; the "
        "other truths follow in the next sections.",
    )
    rep.table(["method", "RMS [d]", "bias [d]", "points"], traced_rows(thresholds))
    rep.section(
        "What each method estimates: its implied threshold",
        "Per level and side, the threshold whose truth contour passes through the method's "
        "estimate (interpolated in the threshold's logarithm); median and 5-95 % range over "
        "levels, sides and repeats. 'below' / 'above': wider than the lowest or narrower than "
        "the highest threshold of the sweep (`analysis/validation/thresholds.py`).",
    )
    rep.table(
        ["method"] + [f"implied {k.replace('_', ' ')} [{_UNIT[k]}]" for k in IMPLIED_KINDS],
        [
            [m] + [implied_text(th.implied.get(k)) for k in IMPLIED_KINDS]
            for m, th in thresholds.items()
        ],
    )
    _bias_figure(rep, thresholds)


def _bias_figure(rep: Report, thresholds: dict[str, MethodThresholds]) -> None:
    caption = (
        "Each method's bias (mean |estimate| - |truth|, particle diameters) against the truth "
        "at every threshold of the sweep; where a curve crosses zero is its implied threshold"
    )
    n = len(IMPLIED_KINDS)
    with rep.figure("fcb_thresholds.png", caption, size=(4.5 * n, 4), ncols=n) as (_, axes):
        axes = np.ravel(axes)
        for ax, kind in zip(axes, IMPLIED_KINDS):
            defs = of_kind(kind)
            x = np.array([d.value for d in defs])
            for m, th in thresholds.items():
                y = [th.errors[d.name].bias_d if d.name in th.errors else np.nan for d in defs]
                ax.plot(x, y, "o-", label=m)
            ax.axhline(0, color="k", lw=0.8)
            ax.set_xscale("log")
            ax.set_xlabel(f"threshold [{_UNIT[kind]}]")
            ax.set_ylabel("bias [d]")
            ax.set_title(kind.replace("_", " "))
        axes[0].legend(fontsize=8)
