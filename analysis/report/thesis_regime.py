"""`silo thesis`'s sections on the thesis's own terms: what Table 3.6 traced (which truth
definition its fitted field reproduces), the thesis on the regime map by each definition, and
the closure test against the testbed's DEM scorecards (:mod:`analysis.thesis.regime`,
:mod:`analysis.thesis.closure`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from analysis.report.residence import compute_dataset
from analysis.report.tools import Report, fmt
from analysis.thesis.closure import closure_test
from analysis.thesis.regime import (
    B_CANDIDATES_M,
    mean_downward_speed_m_s,
    thesis_regime_numbers,
    traced_fit,
)
from analysis.validation.regime import (
    THESIS_FCB_RADIUS_M,
    THESIS_LEVELS_M,
    THESIS_REGIME_NUMBER,
    THESIS_SILO_RADIUS_M,
)
from analysis.validation.thresholds import label as threshold_label
from silo_io.fcb_definitions import TRACED_EQUIVALENT, FcbDefinition

#: The definitions the thesis is placed by: the scorecard's three and the traced-equivalent.
MAP_DEFINITIONS = (
    FcbDefinition("relative_speed", 0.01),
    FcbDefinition("relative_speed", 0.05),
    FcbDefinition("absolute_speed", 1.0),
    TRACED_EQUIVALENT,
)
_KINDS = ("relative_speed", "mean_speed")


def _mm(v) -> str:
    return " / ".join(fmt(x, ".0f", 1000) for x in np.atleast_1d(v))


def traced_section(rep: Report) -> dict:
    """Which threshold's contour in the fitted field reproduces Table 3.6, per kind and B.

    Parameters
    ----------
    rep : the report

    Returns
    -------
    dict
        the numbers (``report.json``'s ``traced_fit``)
    """
    rep.section(
        "What Table 3.6 traced: the truth definition it matches",
        "Table 3.6 is the boundary of moving solid traced by eye through the front wall "
        "during stoppages (§3.4.2, §3.5.4). Through the thesis's fitted kinematic field (half "
        "cylinder, Eq. (5.6), q = 4.97e-4 m^3/s), the threshold of each kind whose contour "
        "fits Table 3.6 best (least RMS over z = 100-500 mm, and over 200-500 mm): a share of "
        "the axis speed, or a share of the mean downward speed "
        f"({1000 * mean_downward_speed_m_s():.2f} mm/s), a fixed speed.",
    )
    rows, numbers = [], []
    for B in B_CANDIDATES_M:
        for kind in _KINDS:
            for z_min in (0.0, 0.2):
                f = traced_fit(kind, B, z_min)
                numbers.append(
                    {
                        "B_m": B,
                        "kind": kind,
                        "z_min_m": z_min,
                        "value": f.value,
                        "speed_mm_per_s": f.speed_mm_per_s,
                        "rms_m": f.rms_m,
                        "contour_m": f.contour_m,
                    }
                )
                rows.append(
                    [
                        fmt(B, ".2f", 1000),
                        kind.replace("_", " "),
                        f"{z_min * 1000:.0f}",
                        f"{f.value:.3g}",
                        fmt(f.speed_mm_per_s, ".2f"),
                        fmt(f.rms_m, ".1f", 1000),
                        _mm(f.contour_m),
                    ]
                )
    rep.table(
        [
            "B [mm]",
            "kind",
            "from z [mm]",
            "best threshold",
            "as a speed [mm/s]",
            "RMS [mm]",
            f"contour at z = 100-500 mm [mm] (Table 3.6: {_mm(THESIS_FCB_RADIUS_M)})",
        ],
        rows,
    )
    rep.md += [
        f"The scorecard's traced-equivalent truth is `{TRACED_EQUIVALENT.name}` "
        f"({TRACED_EQUIVALENT.label}).",
        "",
    ]
    return {"fits": numbers, "traced_equivalent": TRACED_EQUIVALENT.name}


def map_section(rep: Report, B_samples_m=None) -> dict:
    """The thesis's regime number (half-width over R at 300 mm) by each definition, per B, and
    over the B posterior's draws when given.

    Parameters
    ----------
    rep : the report
    B_samples_m : draws of the constant-B posterior [m] (None: the interval is not given)

    Returns
    -------
    dict
        the numbers (``report.json``'s ``regime_map``)
    """
    rep.section(
        "The thesis on the regime map, by the scorecard's definitions",
        "The regime number is the FCB half-width over the axis-to-wall distance at the middle "
        "standard height (300 of 870 mm), by the truth definition named; here through the "
        "thesis's fitted field, as every DEM scenario's is through its measured one. "
        "B = 6.6 mm (§6.3), 7.03 mm (the engineering model fitted here), 8.4 mm (the pooled "
        "centre line).",
    )
    by_B = thesis_regime_numbers(MAP_DEFINITIONS, B_CANDIDATES_M)
    interval = {}
    if B_samples_m is not None and len(B_samples_m):
        qB = np.quantile(np.asarray(B_samples_m, float), [0.05, 0.5, 0.95])
        interval = {k: v.tolist() for k, v in thesis_regime_numbers(MAP_DEFINITIONS, qB).items()}
    rows = []
    for d in MAP_DEFINITIONS:
        iv = interval.get(d.name)
        rows.append(
            [
                d.label,
                " / ".join(f"{v:.2f}" for v in by_B[d.name]),
                f"{iv[1]:.2f} [{iv[0]:.2f}, {iv[2]:.2f}]" if iv else "-",
            ]
        )
    rep.table(["definition", "B = 6.6 / 7.03 / 8.4 mm", "B posterior: median [90 %]"], rows)
    rep.md += [
        f"The calibration's regime-number target is {THESIS_REGIME_NUMBER} (1 %, B = 7.03 mm). "
        "Table 3.6 itself gives 167.6 / 325 = 0.52 at 300 mm.",
        "",
    ]
    return {
        "by_B": {k: v.tolist() for k, v in by_B.items()},
        "B_m": B_CANDIDATES_M,
        "posterior_quantiles": interval,
    }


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


def closure_section(rep: Report, bdc, total_time_s: float, scorecard_dirs) -> dict | None:
    """The closure test against the DEM scorecards in ``scorecard_dirs`` (nothing without them).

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
    cards = load_scorecards(scorecard_dirs)
    if not cards:
        return None
    data = compute_dataset(bdc, total_time_s)
    levels = np.asarray(THESIS_LEVELS_M)
    est = {}
    for m, col in data.columns.items():
        at = [np.nonzero(np.isclose(data.z_m, z))[0] for z in levels]
        est[m] = np.array([col.fcb_m[i[0]] if len(i) else np.nan for i in at])
    res = closure_test(
        est, levels, THESIS_FCB_RADIUS_M, THESIS_SILO_RADIUS_M, cards, THESIS_REGIME_NUMBER
    )
    rep.section(
        "The closure test: the residence-time FCB corrected by the testbed, against Table 3.6",
        f"Each method's FCB from BDC1-3, less its mean error against the traced-equivalent "
        f"truth (`{TRACED_EQUIVALENT.name}`) in the DEM scenarios at the thesis's regime number "
        f"{res.regime_number} ("
        + ", ".join(f"{s} x {w:.2f}" for s, w in res.sources)
        + "), per level, in half widths times R; the 90 % interval from the DEM errors' 5-95 % "
        "range (`analysis/thesis/closure.py`).",
    )
    rows = []
    for m, c in res.methods.items():
        for k in range(len(c.z_m)):
            rows.append(
                [
                    m,
                    f"{c.z_m[k] * 1000:.0f}",
                    fmt(c.traced_m[k], ".0f", 1000),
                    fmt(c.raw_m[k], ".0f", 1000),
                    fmt(c.corrected_m[k], ".0f", 1000),
                    f"{fmt(c.lo_m[k], '.0f', 1000)}-{fmt(c.hi_m[k], '.0f', 1000)}"
                    if np.isfinite(c.corrected_m[k])
                    else "-",
                    ("yes" if c.covered[k] else "no")
                    if np.isfinite(c.corrected_m[k])
                    else "no answer",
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
    with rep.figure(
        "closure.png",
        "Each method's FCB from BDC1-3, raw and corrected by the "
        "testbed (90 % interval), against Table 3.6",
        size=(10, 4),
        ncols=max(1, len(res.methods)),
    ) as (_, axes):
        for ax, (m, c) in zip(np.ravel(axes), res.methods.items()):
            ax.plot(1000 * c.traced_m, 1000 * c.z_m, "ks-", label="Table 3.6")
            ax.plot(1000 * c.raw_m, 1000 * c.z_m, "o--", color="tab:gray", label="raw")
            ax.errorbar(
                1000 * c.corrected_m,
                1000 * c.z_m,
                xerr=[1000 * (c.corrected_m - c.lo_m), 1000 * (c.hi_m - c.corrected_m)],
                fmt="o",
                color="tab:blue",
                capsize=3,
                label="corrected",
            )
            ax.set_title(m)
            ax.set_xlabel("FCB radius [mm]")
            ax.set_ylabel("z [mm]")
        np.ravel(axes)[0].legend(fontsize=8)
    out = {"regime_number": res.regime_number, "sources": res.sources, "methods": res.methods}
    out["other_definitions"] = _closure_by_definition(rep, est, levels, cards)
    out["regime_map"] = regime_map_section(rep, cards)
    out["observables"] = observables_section(rep, bdc, total_time_s, scorecard_dirs)
    return out


#: The truths the correction is also learnt against, to see which one carries to the thesis.
CLOSURE_ALTERNATIVES = (
    "relative_speed@0.01",
    "relative_speed@0.05",
    "absolute_speed@0.4",
    "absolute_speed@1",
    "mean_speed@0.25",
)


def _closure_by_definition(rep: Report, est: dict, levels, cards: list[dict]) -> dict:
    """The closure test's RMS with the correction learnt against other truths of the sweep."""
    rows, numbers = [], {}
    for defn in (TRACED_EQUIVALENT.name, *CLOSURE_ALTERNATIVES):
        res = closure_test(
            est,
            levels,
            THESIS_FCB_RADIUS_M,
            THESIS_SILO_RADIUS_M,
            cards,
            THESIS_REGIME_NUMBER,
            definition=defn,
        )
        numbers[defn] = {m: (c.rms_raw_m, c.rms_corrected_m) for m, c in res.methods.items()}
        rows.append(
            [f"{threshold_label(defn)} (`{defn}`)"]
            + [
                f"{fmt(c.rms_corrected_m, '.0f', 1000)} ({int(c.covered.sum())}/"
                f"{int(np.isfinite(c.corrected_m).sum())})"
                for c in res.methods.values()
            ]
        )
    methods = list(next(iter(numbers.values())))
    rep.md += [
        "The same correction learnt against other truths of the sweep: RMS against Table 3.6 "
        "after the correction [mm] (intervals holding it / levels answered); raw: "
        + ", ".join(
            f"{m} {fmt(v[0], '.0f', 1000)} mm" for m, v in numbers[TRACED_EQUIVALENT.name].items()
        )
        + ".",
        "",
    ]
    rep.table(["DEM truth the correction is learnt against"] + methods, rows)
    return numbers


#: The thesis's regime number over B = 6.6-8.4 mm (:func:`map_section`'s 1 % row).
_THESIS_RANGE = (0.59, 0.67)
_TRUTHS = ("traced-equivalent", "displacement", "relative_speed")


def _method_stat(card: dict, method: str, truth: str) -> tuple[float, float, float, float]:
    """(RMS mean, RMS sd, bias mean, bias sd) [d] of one method against one truth."""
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


def _implied_cell(it: dict | None) -> str:
    if not it or not it.get("n"):
        return "-"

    def v(x):
        if x is None:  # inf in the JSON
            return "above"
        return "below" if x == 0 else f"{x:.3g}"

    return f"{v(it.get('median'))} [{v(it.get('lo'))}, {v(it.get('hi'))}]"


def regime_map_section(rep: Report, cards: list[dict]) -> dict:
    """Each method's error against the regime number around the thesis (traced-equivalent and
    the other truths), each scenario a point with its spread, the thesis's position marked;
    and each method's bias and RMS at the thesis's position, interpolated between the
    scenarios that bracket it.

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
    xs = np.array([c["regime_number"].get("sd") or 0.0 for c in cards], float)
    methods = sorted({m for c in cards for m in (c.get("thresholds") or {})})
    order = np.argsort(x)
    target = THESIS_REGIME_NUMBER
    k = int(np.searchsorted(x[order], target))
    if 0 < k < len(x):
        i0, i1 = order[k - 1], order[k]
        w = (target - x[i0]) / (x[i1] - x[i0])
        picks = [(i0, 1 - w), (i1, w)]
    else:
        picks = [(int(order[0 if k == 0 else -1]), 1.0)]
    rows, numbers = [], {}
    for m in methods:
        for truth in _TRUTHS:
            st = [np.array(_method_stat(cards[i], m, truth)) for i, _ in picks]
            v = sum(wt * s for (_, wt), s in zip(picks, st))
            numbers.setdefault(m, {})[truth] = {
                "rms_d": v[0],
                "rms_sd_d": v[1],
                "bias_d": v[2],
                "bias_sd_d": v[3],
            }
            rows.append(
                [
                    m,
                    truth,
                    f"{fmt(v[2], '+.1f')} ± {fmt(v[3], '.1f')}",
                    f"{fmt(v[0], '.1f')} ± {fmt(v[1], '.1f')}",
                ]
            )
    src = ", ".join(f"{cards[i]['scenario']} ({x[i]:.2f}) x {wt:.2f}" for i, wt in picks)
    rep.section(
        "Each method at the thesis's position on the regime map",
        f"Bias and RMS [particle diameters] at the thesis's regime number {target} (1 %-speed "
        f"definition; {_THESIS_RANGE[0]}-{_THESIS_RANGE[1]} over B), interpolated linearly in "
        f"the regime number between {src}; ± the repeats' standard deviation, interpolated "
        "alike.",
    )
    rep.table(["method", "truth", "bias [d]", "RMS [d]"], rows)
    implied_rows = []
    for i in order:
        th = cards[i].get("thresholds") or {}
        for m in methods:
            imp = (th.get(m) or {}).get("implied") or {}
            implied_rows.append(
                [cards[i]["scenario"], f"{x[i]:.2f}", m]
                + [_implied_cell(imp.get(k)) for k in ("relative_speed", "mean_speed")]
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
        implied_rows,
    )
    caption = (
        "Each FCB method's RMS error [d] against the regime number (1 %-speed half-width over the "
        "half width at 0.345 of the fill), one point a scenario (± sd over repeats), by truth; "
        "the thesis's position shaded"
    )
    with rep.figure(
        "thesis_regime_map.png", caption, size=(4.5 * len(_TRUTHS), 4), ncols=len(_TRUTHS)
    ) as (_, axes):
        for ax, truth in zip(np.ravel(axes), _TRUTHS):
            for m in methods:
                st = np.array([_method_stat(c, m, truth) for c in cards])
                ax.errorbar(
                    x, st[:, 0], xerr=xs, yerr=np.nan_to_num(st[:, 1]), fmt="o", capsize=2, label=m
                )
            ax.axvspan(*_THESIS_RANGE, color="0.85", zorder=0)
            ax.axvline(target, color="0.5", lw=0.8)
            ax.set_title(truth.replace("_", " "))
            ax.set_xlabel("regime number")
            ax.set_ylabel("RMS error [d]")
        np.ravel(axes)[0].legend(fontsize=7)
    return {"regime_number": target, "sources": src, "methods": numbers}


def observables_section(rep: Report, bdc, total_time_s: float, scorecard_dirs) -> dict:
    """The thesis beside each concentric DEM scenario by the observables of
    :mod:`analysis.thesis.observables` (level means), and the scenarios nearest it.

    Parameters
    ----------
    rep : the report
    bdc : Table 3.3 (BDC1-3)
    total_time_s : BDC's total discharge time [s]
    scorecard_dirs : validation output folders (their ``experiments/*/residence_times.csv``)

    Returns
    -------
    dict
        scenario -> {"distance", "observables"}
    """
    from analysis.thesis.observables import LEVELS, distances, observables
    from silo_io.residence_table import ResidenceTable, read_table

    thesis = observables(bdc, total_time_s)
    scen = {}
    for d in scorecard_dirs or ():
        tabs = [read_table(p) for p in sorted(Path(d).glob("experiments/*/residence_times.csv"))]
        tabs = [
            t for t in tabs if t.geometry.get("outlet_centre_m") == t.geometry.get("width_m", 0) / 2
        ]
        if not tabs:
            continue  # an eccentric outlet: BDC is concentric
        # the repeats pooled, as the thesis pooled BDC1-3, at their mean discharge time
        T = float(
            np.mean([t.experiment.discharge_time_s or np.nanmax(t.residence_s) for t in tabs])
        )
        scen[Path(d).name] = observables(ResidenceTable.concat(tabs), T)
    if not scen:
        return {}
    dist = distances(thesis, scen)
    kinds = ("fcb/jump rule", "fcb/inverted V", "fcb/CoV peak", "core_share", "spread", "centre_T")

    def row(name, o):
        cells = [" / ".join(fmt(o.get(f"{k}@{lv}"), ".2f") for lv in LEVELS) for k in kinds]
        return [name, fmt(dist.get(name), ".2f") if name in dist else "-"] + cells

    rep.section(
        "The thesis and the scenarios by what the residence times show",
        "Observables computed the same way from BDC1-3 and from each concentric scenario's "
        "synthetic experiments (`analysis/thesis/observables.py`), per level 1-5: each "
        "method's FCB over the axis-to-wall distance, the inverted V's core share (rings "
        "weighted alike), the rings' mean CoV, the centre marker's time over the discharge "
        "time; the distance is the RMS difference, each observable scaled by its spread over "
        "the scenarios. Nearest first.",
    )
    rows = [row("thesis BDC1-3", thesis)] + [row(n, scen[n]) for n in sorted(scen, key=dist.get)]
    rep.table(["", "distance"] + [k.replace("fcb/", "FCB / R, ") for k in kinds], rows)
    return {n: {"distance": dist[n], "observables": scen[n]} for n in scen} | {"thesis": thesis}
