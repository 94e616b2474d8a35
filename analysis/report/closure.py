"""`silo thesis --closure`'s sections: the closure test (:mod:`analysis.thesis.closure`), the
same correction learnt against other truths of the sweep, and each method's error on the
regime map around the thesis, read from the DEM scenarios' scorecards."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from analysis.report.residence import compute_dataset
from analysis.report.thesis_regime import observables_section
from analysis.report.thresholds import implied_text
from analysis.report.tools import Report, fmt
from analysis.thesis.closure import Closure, bracket, closure_test
from analysis.validation.regime import (
    THESIS_FCB_RADIUS_M,
    THESIS_LEVELS_M,
    THESIS_REGIME_NUMBER,
    THESIS_SILO_RADIUS_M,
)
from analysis.validation.thresholds import label as threshold_label
from silo_io.fcb_definitions import TRACED_EQUIVALENT

#: The truths the correction is also learnt against, to see which one carries to the thesis.
CLOSURE_ALTERNATIVES = (
    "relative_speed@0.01",
    "relative_speed@0.05",
    "absolute_speed@0.4",
    "absolute_speed@1",
    "mean_speed@0.25",
)
#: The thesis's regime number over B = 6.6-8.4 mm (the 1 % row of the regime-map section).
THESIS_RANGE = (0.59, 0.67)
#: The truths of the regime map around the thesis.
MAP_TRUTHS = ("traced-equivalent", "displacement", "relative_speed")


def load_scorecards(scorecard_dirs) -> list[dict]:
    """The ``scorecard.json`` of each validation folder, checked before any work is done.

    Parameters
    ----------
    scorecard_dirs : ``silo validate --out`` folders

    Returns
    -------
    list of dict

    Raises
    ------
    ValueError
        one line naming a folder without a readable scorecard, or one without threshold scores
    """
    cards = []
    for d in scorecard_dirs or ():
        p = Path(d) / "scorecard.json"
        if not p.is_file():
            raise ValueError(f"--closure {d}: no scorecard.json there (run silo validate first)")
        try:
            card = json.loads(p.read_text())
        except json.JSONDecodeError as exc:
            raise ValueError(
                f"--closure {p}: not a scorecard ({exc.msg}, line {exc.lineno})"
            ) from None
        if not isinstance(card, dict) or not card.get("thresholds"):
            raise ValueError(
                f"--closure {p}: no threshold scores (a scorecard of logs without the truth "
                "sweep; validate it again)"
            )
        cards.append(card)
    return cards


def bdc_estimates(bdc, total_time_s: float) -> dict[str, np.ndarray]:
    """Each FCB method's estimate from a model-silo data set at Table 3.6's levels.

    Parameters
    ----------
    bdc : the markers (Table 3.3's BDC1-3, or Table 3.5's BDE1-2)
    total_time_s : the data set's total discharge time [s]

    Returns
    -------
    dict
        method -> (5,) FCB radius [m] at z = 100-500 mm (NaN: no answer)
    """
    data = compute_dataset(bdc, total_time_s)
    out = {}
    for m, col in data.columns.items():
        at = [np.nonzero(np.isclose(data.z_m, z))[0] for z in THESIS_LEVELS_M]
        out[m] = np.array([col.fcb_m[i[0]] if len(i) else np.nan for i in at])
    return out


def closure_section(rep: Report, bdc, total_time_s: float, scorecard_dirs) -> dict | None:
    """The closure test against the DEM scorecards in ``scorecard_dirs``, and the sections that
    read the same scorecards (nothing without them).

    Parameters
    ----------
    rep : the report
    bdc : Table 3.3 (BDC1-3)
    total_time_s : BDC's total discharge time [s]
    scorecard_dirs : folders holding ``scorecard.json`` (the scenarios around the thesis)

    Returns
    -------
    dict or None
        the numbers (``report.json``'s ``closure``)
    """
    every = load_scorecards(scorecard_dirs)
    kinds = [outlet_of(d) for d in scorecard_dirs or ()]
    cards = [c for c, k in zip(every, kinds) if k == "concentric"]
    eccentric = [c for c, k in zip(every, kinds) if k == "fully-eccentric"]
    if not cards:
        return None
    est = bdc_estimates(bdc, total_time_s)
    res = _closure(est, cards, TRACED_EQUIVALENT.name)
    rep.section(
        "The closure test: the residence-time FCB corrected by the testbed, against Table 3.6",
        f"Each method's FCB from BDC1-3, less its mean error against the traced-equivalent "
        f"truth (`{TRACED_EQUIVALENT.name}`) in the DEM scenarios at the thesis's regime number "
        f"{res.regime_number} ("
        + ", ".join(f"{s} x {w:.2f}" for s, w in res.sources)
        + "), per level, in half widths times R; the 90 % interval from the DEM errors' 5-95 % "
        "range (`analysis/thesis/closure.py`).",
    )
    _closure_tables(rep, res)
    _closure_figure(rep, res)
    return {
        "regime_number": res.regime_number,
        "sources": res.sources,
        "methods": res.methods,
        "other_definitions": _closure_by_definition(rep, est, cards),
        "eccentric": _eccentric_closure(rep, eccentric),
        "regime_map": regime_map_section(rep, cards),
        "observables": observables_section(
            rep, bdc, total_time_s, [d for d, k in zip(scorecard_dirs, kinds) if k == "concentric"]
        ),
    }


def outlet_of(validation_dir) -> str:
    """The outlet position of a validation's scenario, from its synthetic experiments' geometry
    header: ``concentric``, ``fully-eccentric`` (against a wall) or ``half-eccentric``.

    Parameters
    ----------
    validation_dir : a ``silo validate --out`` folder

    Returns
    -------
    str
        (``unknown`` without an experiment table)
    """
    from silo_io.residence_table import read_table

    tables = sorted(Path(validation_dir).glob("experiments/*/residence_times.csv"))
    if not tables:
        return "unknown"
    g = read_table(tables[0]).geometry
    c, width, ow = g.get("outlet_centre_m"), g.get("width_m"), g.get("outlet_width_m", 0.0)
    if c is None or width is None:
        return "unknown"
    if np.isclose(c, width / 2):
        return "concentric"
    if np.isclose(c, ow / 2) or np.isclose(c, width - ow / 2):
        return "fully-eccentric"
    return "half-eccentric"


def _eccentric_closure(rep: Report, cards: list[dict]) -> dict | None:
    """BDE1-2 corrected by the fully eccentric DEM scenarios, against Table 3.6's eccentric
    column (an equivalent radius of the FCB's cross-section, so only indicative)."""
    if not cards:
        return None
    from analysis.thesis.loaders import load_table_3_5, load_table_3_6
    from analysis.thesis.tables import thesis_facts

    T = float(np.mean(thesis_facts()["model_silo"]["discharge_time_bde_s"]))
    est = bdc_estimates(load_table_3_5(), T)
    res = _closure(est, cards, TRACED_EQUIVALENT.name, load_table_3_6()["eccentric_m"])
    rep.section(
        "The closure test, fully eccentric: BDE1-2 against Table 3.6's eccentric column",
        "As above, with the fully eccentric DEM scenarios ("
        + ", ".join(f"{s} x {w:.2f}" for s, w in res.sources)
        + "). Table 3.6's eccentric FCB is an equivalent radius of the channel's cross-section, "
        "the methods' a distance from the outlet axis along the template's lines: indicative "
        "only. BDH1-2 have no measured FCB to compare with.",
    )
    _closure_tables(rep, res)
    return {"sources": res.sources, "methods": res.methods}


def _closure(
    est: dict, cards: list[dict], definition: str, traced_m=THESIS_FCB_RADIUS_M
) -> Closure:
    return closure_test(
        est,
        THESIS_LEVELS_M,
        traced_m,
        THESIS_SILO_RADIUS_M,
        cards,
        THESIS_REGIME_NUMBER,
        definition=definition,
    )


def _closure_tables(rep: Report, res: Closure) -> None:
    rows = []
    for m, c in res.methods.items():
        for k in range(len(c.z_m)):
            answered = np.isfinite(c.corrected_m[k])
            mm = lambda v: fmt(v, ".0f", 1000)  # noqa: E731
            rows.append(
                [
                    m,
                    f"{c.z_m[k] * 1000:.0f}",
                    mm(c.traced_m[k]),
                    mm(c.raw_m[k]),
                    mm(c.corrected_m[k]),
                    f"{mm(c.lo_m[k])} to {mm(c.hi_m[k])}" if answered else "-",
                    ("yes" if c.covered[k] else "no") if answered else "no answer",
                ]
            )
    rep.table(
        [
            "method",
            "z [mm]",
            "Table 3.6 [mm]",
            "raw [mm]",
            "corrected [mm]",
            "90 % interval [mm]",
            "holds Table 3.6",
        ],
        rows,
    )
    rep.table(
        ["method", "RMS raw [mm]", "RMS corrected [mm]", "intervals holding Table 3.6"],
        [
            [
                m,
                fmt(c.rms_raw_m, ".1f", 1000),
                fmt(c.rms_corrected_m, ".1f", 1000),
                f"{int(c.covered.sum())} of {int(np.isfinite(c.corrected_m).sum())} answered",
            ]
            for m, c in res.methods.items()
        ],
    )


def _closure_figure(rep: Report, res: Closure) -> None:
    caption = (
        "Each method's FCB from BDC1-3, raw and corrected by the testbed (90 % interval), "
        "against Table 3.6"
    )
    n = max(1, len(res.methods))
    with rep.figure("closure.png", caption, size=(10, 4), ncols=n) as (_, axes):
        for ax, (m, c) in zip(np.ravel(axes), res.methods.items()):
            z = 1000 * c.z_m
            ax.plot(1000 * c.traced_m, z, "ks-", label="Table 3.6")
            ax.plot(1000 * c.raw_m, z, "o--", color="tab:gray", label="raw")
            err = [1000 * (c.corrected_m - c.lo_m), 1000 * (c.hi_m - c.corrected_m)]
            ax.errorbar(
                1000 * c.corrected_m,
                z,
                xerr=err,
                fmt="o",
                color="tab:blue",
                capsize=3,
                label="corrected",
            )
            ax.set_title(m)
            ax.set_xlabel("FCB radius [mm]")
            ax.set_ylabel("z [mm]")
        np.ravel(axes)[0].legend(fontsize=8)


def _closure_by_definition(rep: Report, est: dict, cards: list[dict]) -> dict:
    """The closure test's RMS with the correction learnt against other truths of the sweep."""
    rows, numbers = [], {}
    for defn in (TRACED_EQUIVALENT.name, *CLOSURE_ALTERNATIVES):
        res = _closure(est, cards, defn)
        numbers[defn] = {m: (c.rms_raw_m, c.rms_corrected_m) for m, c in res.methods.items()}
        rows.append(
            [f"{threshold_label(defn)} (`{defn}`)"]
            + [
                f"{fmt(c.rms_corrected_m, '.0f', 1000)} ({int(c.covered.sum())}/"
                f"{int(np.isfinite(c.corrected_m).sum())})"
                for c in res.methods.values()
            ]
        )
    raw = numbers[TRACED_EQUIVALENT.name]
    rep.md += [
        "The same correction learnt against other truths of the sweep: RMS against Table 3.6 "
        "after the correction [mm] (intervals holding it / levels answered); raw: "
        + ", ".join(f"{m} {fmt(v[0], '.0f', 1000)} mm" for m, v in raw.items())
        + ".",
        "",
    ]
    rep.table(["DEM truth the correction is learnt against"] + list(raw), rows)
    return numbers


def method_stat(card: dict, method: str, truth: str) -> tuple[float, float, float, float]:
    """One method's error against one truth over a scenario's repeats, from its scorecard.

    Parameters
    ----------
    card : the scenario's ``scorecard.json`` contents
    method : the FCB method (``fan edge``: the stream-tube fan's edges)
    truth : ``traced-equivalent`` or a headline truth definition

    Returns
    -------
    tuple of float
        RMS mean, RMS sd, bias mean, bias sd [particle diameters] (NaN: not scored)
    """
    if truth == "traced-equivalent":
        runs = ((card.get("thresholds") or {}).get(method) or {}).get("traced_by_run") or []
        if not runs:
            return (np.nan,) * 4
        b, r = np.array(runs, float).T
        sd = lambda v: float(np.std(v, ddof=1)) if len(v) > 1 else np.nan  # noqa: E731
        return float(np.mean(r)), sd(r), float(np.mean(b)), sd(b)
    agg = card.get("aggregate") or {}
    agg = (
        (agg.get("inverse_fcb") or {})
        if method == "fan edge"
        else (agg.get("fcb") or {}).get(method, {})
    )
    agg = agg.get(truth)
    if not agg:
        return (np.nan,) * 4
    g = lambda k, f: (agg.get(k) or {}).get(f)  # noqa: E731
    vals = (g("rms_d", "mean"), g("rms_d", "sd"), g("bias_d", "mean"), g("bias_d", "sd"))
    return tuple(np.nan if v is None else float(v) for v in vals)


def regime_map_section(rep: Report, cards: list[dict]) -> dict:
    """Each method's bias and RMS at the thesis's position, interpolated between the scenarios
    that bracket it; each method's implied threshold by scenario; and the figure of each
    method's error against the regime number (each scenario a point with its spread, the
    thesis's position marked).

    Parameters
    ----------
    rep : the report
    cards : the scenarios' ``scorecard.json`` contents

    Returns
    -------
    dict
        the interpolated numbers
    """
    cards = [c for c in cards if (c.get("regime_number") or {}).get("mean") is not None]
    if not cards:
        return {}
    x = np.array([c["regime_number"]["mean"] for c in cards], float)
    methods = sorted({m for c in cards for m in (c.get("thresholds") or {})})
    picks = bracket(x, THESIS_REGIME_NUMBER)
    numbers = _at_thesis(rep, cards, x, methods, picks)
    _implied_table(rep, cards, x, methods)
    _regime_map_figure(rep, cards, x, methods)
    src = ", ".join(f"{cards[i]['scenario']} x {w:.2f}" for i, w in picks)
    return {"regime_number": THESIS_REGIME_NUMBER, "sources": src, "methods": numbers}


def _at_thesis(rep: Report, cards, x, methods, picks) -> dict:
    rows, numbers = [], {}
    for m in methods:
        for truth in MAP_TRUTHS:
            v = sum(w * np.array(method_stat(cards[i], m, truth)) for i, w in picks)
            numbers.setdefault(m, {})[truth] = dict(
                zip(("rms_d", "rms_sd_d", "bias_d", "bias_sd_d"), v)
            )
            rows.append(
                [
                    m,
                    truth,
                    f"{fmt(v[2], '+.1f')} ± {fmt(v[3], '.1f')}",
                    f"{fmt(v[0], '.1f')} ± {fmt(v[1], '.1f')}",
                ]
            )
    src = ", ".join(f"{cards[i]['scenario']} ({x[i]:.2f}) x {w:.2f}" for i, w in picks)
    rep.section(
        "Each method at the thesis's position on the regime map",
        f"Bias and RMS [particle diameters] at the thesis's regime number {THESIS_REGIME_NUMBER} "
        f"(1 %-speed definition; {THESIS_RANGE[0]}-{THESIS_RANGE[1]} over B), interpolated "
        f"linearly in the regime number between {src}; ± the repeats' standard deviation, "
        "interpolated alike.",
    )
    rep.table(["method", "truth", "bias [d]", "RMS [d]"], rows)
    return numbers


def _implied_table(rep: Report, cards, x, methods) -> None:
    rows = []
    for i in np.argsort(x):
        th = cards[i].get("thresholds") or {}
        for m in methods:
            imp = (th.get(m) or {}).get("implied") or {}
            rows.append(
                [cards[i]["scenario"], f"{x[i]:.2f}", m]
                + [implied_text(imp.get(k), with_n=False) for k in ("relative_speed", "mean_speed")]
            )
    rep.md += [
        "Each method's implied threshold by scenario (median [5-95 %] over levels, sides and "
        "repeats; `analysis/validation/thresholds.py`): how what it estimates moves with the "
        "regime number.",
        "",
    ]
    rep.table(
        [
            "scenario",
            "regime number",
            "method",
            "share of the axis speed",
            "share of the mean speed",
        ],
        rows,
    )


def _regime_map_figure(rep: Report, cards, x, methods) -> None:
    xs = np.array([c["regime_number"].get("sd") or 0.0 for c in cards], float)
    caption = (
        "Each FCB method's RMS error [d] against the regime number (1 %-speed half-width over the "
        "half width at 0.345 of the fill), one point a scenario (± sd over repeats), by truth; "
        "the thesis's position shaded"
    )
    n = len(MAP_TRUTHS)
    with rep.figure("thesis_regime_map.png", caption, size=(4.5 * n, 4), ncols=n) as (_, axes):
        for ax, truth in zip(np.ravel(axes), MAP_TRUTHS):
            for m in methods:
                st = np.array([method_stat(c, m, truth) for c in cards])
                ax.errorbar(
                    x, st[:, 0], xerr=xs, yerr=np.nan_to_num(st[:, 1]), fmt="o", capsize=2, label=m
                )
            ax.axvspan(*THESIS_RANGE, color="0.85", zorder=0)
            ax.axvline(THESIS_REGIME_NUMBER, color="0.5", lw=0.8)
            ax.set_title(truth.replace("_", " "))
            ax.set_xlabel("regime number")
            ax.set_ylabel("RMS error [d]")
        np.ravel(axes)[0].legend(fontsize=7)
