"""The validation report of one scenario: the scorecard as markdown, PNG figures and JSON.

Fields of ``scorecard.json``: ``scenario``, ``seeds``, ``measurement`` (the model applied),
``timing`` (wall times, parallel efficiency), ``aggregate`` (means and spreads over the
repeats, :class:`analysis.validation.ensemble.Aggregate`), ``runs`` (every run's scores,
:class:`analysis.validation.records.RunScore`), ``adaptive`` (the adaptive template against
the standard one on the same runs, :class:`analysis.validation.seeding.SeedingComparison`).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from analysis.report.tools import Report, fmt, plt
from analysis.validation.ensemble import (
    Aggregate,
    PooledCoverage,
    PosteriorAggregate,
    Stats,
    aggregate,
    stats,
)
from analysis.validation.records import AdaptiveScores, InverseScore, RunScore
from analysis.validation.seeding import SeedingComparison, TemplateScore, compare_seeding
from analysis.validation.truth_extract import WINDOW, window_frames
from silo_io.mcap_contract import FCB_DEFINITIONS
from silo_io.run_log import read_run

DEFINITIONS = FCB_DEFINITIONS  # the truth definitions of the MCAP contract


def _ms(st: Stats | dict | None, spec=".2f", scale=1.0) -> str:
    """``mean ± sd`` of a :class:`Stats`, or of its scorecard JSON (``-`` where missing)."""
    st = st if isinstance(st, Stats) else Stats.from_dict(st)
    mean, sd = st.mean, st.sd
    if not math.isfinite(mean):
        return "-"
    return fmt(mean, spec, scale) + (
        "" if not math.isfinite(sd) else " ± " + fmt(sd, spec.replace("+", ""), scale)
    )


def _degenerate(k: int, runs: int) -> str:
    """The note on ``k`` degenerate fans of ``runs``."""
    return f" ({k} of {runs} fans degenerate, a tube squeezed to zero width)" if k else ""


def parallel_efficiency(timing: dict, repeats: int) -> float:
    """One run's mean wall time times the runs each worker must do in sequence, over the whole
    validation's wall time (1 = perfect; the issue asks >= 0.8 for 2 repeats on 2 cores).

    Parameters
    ----------
    timing : the validation's ``wall_s``, ``run_wall_s``, ``workers``, ``reused_runs``
    repeats : the runs

    Returns
    -------
    float
        [-]; NaN when runs were reused
    """
    runs = [t for t in timing.get("run_wall_s", []) if t]
    workers = timing.get("workers") or repeats
    if not runs or not timing.get("wall_s") or timing.get("reused_runs"):
        return math.nan  # reused runs: nothing was run in parallel
    return float(np.mean(runs)) * math.ceil(repeats / min(workers, repeats)) / timing["wall_s"]


def write_report(
    out: Path,
    scenario,
    run_dirs: list[str],
    scores: list[RunScore],
    adaptive: AdaptiveScores | None,
    measurement,
    timing: dict,
    regimes: list | None = None,
) -> Path:
    """Write ``OUT/scorecard.md``, its figures and ``OUT/scorecard.json``.

    Parameters
    ----------
    out : the output folder
    scenario : the scenario validated
    run_dirs : each run's directory
    scores : each run's :class:`~analysis.validation.records.RunScore`, the pilot first
    adaptive : the runs after the pilot on the other templates (None: not read)
    measurement : the measurement model applied
    timing : the validation's wall times [s]
    regimes : each run's measured flow regime (:class:`analysis.validation.regime.Regime`)

    Returns
    -------
    pathlib.Path
        ``scorecard.md``
    """
    out = Path(out)
    rep = Report(out, f"Validation scorecard: {scenario.name}")
    agg = aggregate(scores)
    d = scenario.material.diameter_m
    eff = parallel_efficiency(timing, len(scores))
    rep.md += [
        f"{scenario.description}. {len(scores)} repeated runs (seeds "
        f"{', '.join(Path(r).name.rsplit('seed', 1)[-1] for r in run_dirs)}), particle "
        f"diameter d = {d * 1000:.1f} mm, half width {scenario.geometry.width_m / 2:.3f} m. "
        f"Measurement model: {asdict(measurement)}. Means ± standard deviation over the "
        "repeats; the CoV peak is scored once, on the pooled repeats (as the thesis pooled "
        "BDC1-3). Methods and truth: `analysis/validation/scorecard.py`, `analysis/validation/truth_extract.py`.",
        "",
        f"Wall time {timing['wall_s']:.0f} s (simulation {timing['simulate_wall_s']:.0f} s; "
        f"one run {fmt(np.mean([t for t in timing['run_wall_s'] if t]), '.0f')} s); "
        + (
            f"parallel efficiency {fmt(eff, '.2f')}."
            if not timing.get("reused_runs")
            else f"{timing['reused_runs']} finished run(s) reused, so no parallel efficiency "
            "(`docs/performance.md` has the measured one)."
        ),
        "",
    ]
    if regimes:
        regime_section(rep, regimes)
    _fcb_section(rep, agg)
    _models_section(rep, agg, len(scores))
    adaptive_json = _adaptive_section(rep, adaptive, scores)
    _figures(rep, run_dirs[0], scores[0], d)
    error_bar_figure(rep, agg)
    rep.numbers = {
        "scenario": scenario.name,
        "measurement": asdict(measurement),
        "timing": timing | {"parallel_efficiency": eff},
        "aggregate": agg,
        "runs": [s.to_dict() for s in scores],
        "adaptive": adaptive_json,
        "regime": [r.to_dict() for r in regimes or []],
        "regime_number": stats([r.regime_number for r in regimes or []]),
    }
    return rep.write("scorecard")  # scorecard.md and scorecard.json


def _figures(rep: Report, run_dir: str, score: RunScore, d: float) -> None:
    log = read_run(Path(run_dir) / "run.mcap", particles=False, fields=True)
    _fcb_over_flow_figure(rep, log, score)
    _velocity_profile_figure(rep, log, score.inverse)
    _residence_field_figure(rep, score.table)


def _fcb_over_flow_figure(rep: Report, log, score: RunScore) -> None:
    """Run 1's truth FCBs and the inferred ones over the fully developed speed field."""
    axis = log.geometry["outlet_centre_m"]
    frames = [i for i in window_frames(log) if i < len(log.fields)]
    with rep.figure(
        "fcb_over_flow.png",
        "Run 1: truth FCB (three definitions) and the inferred "
        "ones over the time-averaged speed field of the fully developed window",
        size=(7, 6),
    ) as (fig, ax):
        if frames:
            f0 = log.fields[frames[0]]
            speed = np.nanmean(
                [np.hypot(log.fields[i]["vx"], log.fields[i]["vz"]) for i in frames], axis=0
            )
            nz, nx = speed.shape
            cell = f0["cell_m"]
            im = ax.imshow(
                speed,
                origin="lower",
                extent=[-axis, nx * cell - axis, 0, nz * cell],
                cmap="viridis",
                aspect="auto",
            )
            fig.colorbar(im, ax=ax, label="speed [m/s]")
        z = score.fcb.z_m
        for defn, st in zip(DEFINITIONS, ("w-", "w--", "w:")):
            tr = score.fcb.truth[defn]
            ax.plot(tr["left"], z, st, lw=1.5, label=f"truth: {defn}")
            ax.plot(tr["right"], z, st, lw=1.5)
        for (m, mk), col in zip(
            (("jump rule", "o"), ("inverted V", "^"), ("CoV peak", "d")), ("C1", "C3", "C6")
        ):
            if m not in score.fcb.methods:
                continue
            est = score.fcb.methods[m]["displacement"].estimate_m
            n = len(z)
            ax.plot(-est[:n], z, mk, color=col, label=m)
            ax.plot(est[n : 2 * n], z, mk, color=col)
        ax.set_xlabel("offset from the outlet axis [m]")
        ax.set_ylabel("z [m]")
        ax.legend(fontsize=7, loc="upper right")


def _velocity_profile_figure(rep: Report, log, inv: InverseScore | None) -> None:
    """The stream-tube fan's speeds against the truth profile at one height (if fitted)."""
    if inv is None or inv.speed_m_s is None or not log.fields:
        return
    from analysis.validation.truth_extract import speed_profile_truth

    axis = log.geometry["outlet_centre_m"]
    half = log.geometry["width_m"]
    x = np.linspace(-axis, half - axis, 200)
    with rep.figure(
        "velocity_profile.png",
        f"Run 1: downward speed at z = "
        f"{inv.z_profile_m:.3f} m, the stream-tube fan's (one point per tube, "
        "at its middle) against the simulator's time-averaged profile over the "
        "fully developed window",
        size=(7, 4),
    ) as (fig, ax):
        w = speed_profile_truth(log, inv.z_profile_m, x)
        ax.plot(x, w, "k-", lw=1.2, label="truth (coarse-grained field)")
        if inv.degenerate:
            ax.set_ylim(0, 2.5 * float(np.max(w)))  # a degenerate tube would flatten the rest
        ax.plot(
            inv.mid_m,
            inv.speed_m_s,
            "o",
            color="C3",
            label=f"stream tubes (RMS {fmt(inv.speed_rel_rms, '.2f')} of the peak)",
        )
        ax.set_xlabel("offset from the outlet axis [m]")
        ax.set_ylabel("downward speed [m/s]")
        ax.legend(fontsize=8)


def _residence_field_figure(rep: Report, table) -> None:
    """The synthetic experiment's residence times against offset, one line a level."""
    with rep.figure(
        "residence_field.png",
        "Run 1: the synthetic experiment's residence times, level by level",
        size=(7, 4.5),
    ) as (fig, ax):
        dist = table.offset_m
        for lv in np.unique(table.level):
            m = table.level == lv
            o = np.argsort(dist[m])
            ax.plot(
                dist[m][o],
                table.residence_s[m][o],
                "o-",
                ms=3,
                label=f"z = {table.z_m[m][0]:.2f} m",
            )
        ax.set_xlabel("offset from the outlet axis [m]")
        ax.set_ylabel("residence time [s] (gaps: never left)")
        ax.legend(fontsize=6)


def error_bar_figure(rep: Report, agg: Aggregate) -> None:
    """FCB RMS error per method and truth definition, mean and spread over the repeats.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    agg : the aggregate
    """
    methods = list(agg.fcb)
    with rep.figure(
        "fcb_errors.png",
        "FCB RMS error per method against each truth definition "
        "(mean and standard deviation over the repeats)",
        size=(7, 4),
    ) as (fig, ax):
        x = np.arange(len(methods))
        for k, defn in enumerate(DEFINITIONS):
            m = [agg.fcb[mm][defn].rms_d.mean for mm in methods]
            sd = [agg.fcb[mm][defn].rms_d.sd for mm in methods]
            ax.bar(x + (k - 1) * 0.27, m, 0.27, yerr=np.nan_to_num(sd), capsize=3, label=defn)
        ax.set_xticks(x, methods)
        ax.set_ylabel("RMS error [particle diameters]")
        ax.legend(fontsize=8)


#: the coverage an interval must reach to be called calibrated (issue 14 item 4)
COVERAGE_TARGET = (0.8, 0.95)


def interval_table(rep: Report, agg: Aggregate) -> None:
    """The FCB intervals' coverage of the truth, pooled over levels, sides and repeats, and their
    mean width (issue 14 items 2 and 4; :mod:`analysis.methods.intervals`).

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    agg : the aggregate
    """
    lo, hi = COVERAGE_TARGET
    rep.section(
        "FCB intervals: how often they hold the truth",
        "Each method's stated interval (the jump rule's bracketing rings; for the inverted V "
        "and the CoV peak a 90 % bootstrap over markers; for the stream-tube fan's edges a "
        "90 % interval linearised at the fit) against each truth definition: the share of "
        "levels and sides, pooled "
        f"over the repeats, where the truth lies inside; calibrated when it is {lo}-{hi}.",
    )
    rows = []
    methods = dict(agg.fcb)
    if agg.inverse_fcb is not None:
        methods["stream-tube fan"] = agg.inverse_fcb
    for m, defs in methods.items():
        for defn in DEFINITIONS:
            if defn not in defs:
                continue
            c = defs[defn].coverage
            if not c.interval:
                continue
            share = c.share
            ok = (
                "yes"
                if lo <= share <= hi
                else ("no (too narrow)" if share < lo else "no (too wide)")
            )
            rows.append(
                [
                    m,
                    c.interval,
                    defn,
                    f"{share:.2f} ({c.covered}/{c.n})" if c.n else "-",
                    _ms(defs[defn].interval_width_d, ".1f"),
                    ok if c.n else "-",
                ]
            )
    rep.table(["method", "interval", "truth", "coverage", "width [d]", "calibrated"], rows)


def level_table(rep: Report, per: dict, defn: str = "displacement") -> None:
    """Per-level FCB errors against one truth definition, mean ± sd over the repeats [d].

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    per : :attr:`~analysis.validation.ensemble.Aggregate.fcb_per_level`
    defn : the truth definition
    """
    methods = list(per)
    first = per[methods[0]][defn]
    keys = sorted(set(zip(np.round(first.z_m, 6), first.side)), key=lambda k: (-k[0], k[1]))
    rep.md += [
        f"Per level and side, against the {defn} truth [d] (mean ± sd over the repeats; "
        "'-': no estimate or no truth there; every definition is in `scorecard.json`, "
        "`aggregate.fcb_per_level`):",
        "",
    ]
    rows = []
    for z, side in keys:
        row = [f"{z:.3f}", side]
        for m in methods:
            e = per[m][defn]
            i = [
                k
                for k in range(len(e.side))
                if e.side[k] == side and round(float(e.z_m[k]), 6) == z
            ]
            row.append(_ms(Stats(e.mean_d[i[0]], e.sd_d[i[0]], 0), "+.1f") if i else "-")
        rows.append(row)
    rep.table(["z [m]", "side"] + methods, rows)


def level_figure(rep: Report, per: dict) -> None:
    """FCB error against height, one panel per truth definition, each method per side.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    per : :attr:`~analysis.validation.ensemble.Aggregate.fcb_per_level`
    """
    methods = list(per)
    with rep.figure(
        "fcb_error_by_level.png",
        "FCB error at each level (filled: left side, open: "
        "right; bars: standard deviation over the repeats) against each truth "
        "definition; > 0: the method puts the FCB too far out",
        size=(11, 4.2),
        ncols=3,
        sharey=True,
    ) as (fig, axes):
        for ax, defn in zip(axes[0], DEFINITIONS):
            for k, m in enumerate(methods):
                e = per[m][defn]
                side = np.array(e.side)
                for sd_name, face in (("left", f"C{k}"), ("right", "none")):
                    sel = side == sd_name
                    zz = np.asarray(e.z_m, float)
                    # methods side by side: a small vertical shift, a share of the level spacing
                    shift = 0.12 * k * (np.ptp(zz) / max(len(np.unique(zz)) - 1, 1))
                    ax.errorbar(
                        np.asarray(e.mean_d)[sel],
                        zz[sel] + shift,
                        xerr=np.nan_to_num(np.asarray(e.sd_d)[sel]),
                        fmt="o",
                        color=f"C{k}",
                        mfc=face,
                        ms=5,
                        capsize=2,
                        label=m if sd_name == "left" else None,
                    )
            ax.axvline(0, color="k", lw=0.8)
            ax.set_title(defn.replace("_", " "), fontsize=10)
            ax.set_xlabel("error [particle diameters]")
        axes[0][0].set_ylabel("level height z [m]")
        axes[0][0].legend(fontsize=8)


def headline_table(reports: list[Path]) -> list[str]:
    """Markdown lines for the combined scorecard (``docs/validation.md``): one row per scenario
    of the headline scores, read from the ``scorecard.json`` beside each ``scorecard.md``
    (mean ± sd over the repeats).

    Parameters
    ----------
    reports : each scenario's ``scorecard.md``

    Returns
    -------
    list of str
    """
    rows = []
    for rep in reports:
        js = rep.with_suffix(".json")
        if not js.exists():
            continue
        card = json.loads(js.read_text())
        a = card["aggregate"]
        fcb = {
            m: a["fcb"].get(m, {}).get("displacement", {})
            for m in ("jump rule", "inverted V", "CoV peak")
        }
        jump = _ms(fcb["jump rule"].get("rms_d"), ".1f")
        answered = (fcb["jump rule"].get("answered") or {}).get("mean")
        if answered is not None and math.isfinite(answered):
            jump = "no answer" if jump == "-" else jump + f" ({answered:.0%})"
        fan = (a.get("inverse_fcb") or {}).get("displacement", {}).get("rms_d")
        B = " / ".join(
            _ms(a.get(k), ".1f", 1000) for k in ("B_fit_m", "B_centre_line_m", "B_truth_m")
        )
        core = _ms(a.get("inverse_speed_rel_rms_core"), ".2f") + _degenerate(
            a.get("inverse_degenerate_runs") or 0, len(card.get("runs", []))
        )
        rn = _ms(card.get("regime_number"), ".2f")
        rows.append(
            f"| {card['scenario']} | {rn} | {jump} | {_ms(fcb['inverted V'].get('rms_d'), '.1f')} | "
            f"{_ms(fcb['CoV peak'].get('rms_d'), '.1f')} | {_ms(fan, '.1f')} | {B} | "
            f"{_ms(a.get('dilation_error'), '+.3f')} | {_ms(a.get('rms_share'), '.0f', 100)} | "
            f"{core} |"
        )
    if not rows:
        return []
    return [
        "## Headline numbers",
        "",
        "FCB: RMS error over the levels against the displacement truth [particle diameters] "
        "(jump rule: the share of levels it answers); the stream-tube fan's edges likewise. "
        "B [mm]: engineering-model fit / centre-line method / measured in the simulated flow. "
        "Dilation: inferred minus true. Model RMS: the engineering model's residence-time "
        "RMS as a share of the discharge time [%]. Core speeds: the stream tubes' central "
        "half against the true profile (RMS / peak). Means ± sd over the repeats; each "
        "scenario's section below has every truth definition and the adaptive seeding.",
        "",
        "Regime number: the channel's half-width over the axis-to-wall distance at mid "
        "height (about 0.5 in the thesis's silo; 1: the channel fills the silo).",
        "",
        "| scenario | regime number | jump rule [d] | inverted V [d] | CoV peak [d] | "
        "fan edge [d] | B fit / centre / measured [mm] | dilation error | model RMS [%] | "
        "core speeds |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
    ]


def regime_section(rep: Report, regimes: list) -> None:
    """The runs' measured flow regime beside the thesis's (:mod:`analysis.report.regime`).

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    regimes : each run's :class:`~analysis.validation.regime.Regime`
    """
    from analysis.report.regime import regime_figure, regime_table

    regs = list(regimes)
    rep.section(
        "Flow regime (measured from the truth)",
        f"Fully developed window ({100 * WINDOW[0]:.0f}-{100 * WINDOW[1]:.0f} % of the exits); "
        "the thesis's model silo had "
        "internal funnel flow (Table 3.6). Regime number: channel half-width over the "
        "axis-to-wall distance at the middle standard height (1 %-speed definition): "
        + ", ".join(f"{r.regime_number:.2f}" for r in regs)
        + ". Definitions: "
        "`analysis/validation/regime.py`.",
    )
    rep.md += regime_table(regs) + [""]
    regime_figure(regs, rep.out / "regime.png")
    rep.md += [
        "![flow regime](regime.png)",
        "",
        "*Channel half-width against height (each truth definition) beside Table 3.6.*",
        "",
    ]


def regime_map(reports: list[Path], png: Path, link: str) -> list[str]:
    """The regime map of the combined scorecard: each FCB method's RMS error (displacement truth),
    in particle diameters and in half widths, against the scenario's regime number.

    Parameters
    ----------
    reports : each scenario's ``scorecard.md``
    png : the figure to write
    link : the figure's link from the markdown

    Returns
    -------
    list of str
        a table and the figure's link
    """
    rows, pts = [], {}
    for rep in reports:
        js = rep.with_suffix(".json")
        if not js.exists():
            continue
        card = json.loads(js.read_text())
        rn = (card.get("regime_number") or {}).get("mean")
        if rn is None or not math.isfinite(rn):
            continue
        a = card["aggregate"]
        cells = []
        for m in ("jump rule", "inverted V", "CoV peak"):
            st = a["fcb"].get(m, {}).get("displacement", {})
            d_, hw = (
                (st.get("rms_d") or {}).get("mean"),
                (st.get("rms_half_width") or {}).get("mean"),
            )
            pts.setdefault(m, []).append((rn, d_, hw))
            cells.append(f"{fmt(d_, '.1f')} / {fmt(hw, '.2f')}")
        fan = ((a.get("inverse_fcb") or {}).get("displacement", {}).get("rms_d") or {}).get("mean")
        pts.setdefault("fan edge", []).append((rn, fan, math.nan))
        cells.append(fmt(fan, ".1f"))
        rows.append((rn, f"| {card['scenario']} | {rn:.2f} | " + " | ".join(cells) + " |"))
    if not rows:
        return []
    ratios = rate_ratios(reports)
    regime_map_figure(pts, png)
    return [
        "## Regime map",
        "",
        "Each FCB method's RMS error against the displacement truth (particle diameters / "
        "half widths) by the scenario's regime number (the channel's half-width over the "
        "axis-to-wall distance at mid height, 1 %-speed truth; mean over the repeats): "
        "about 0.5 is the thesis's internal funnel flow, 1 a channel that fills the silo.",
        "",
        "| scenario | regime number | jump rule | inverted V | CoV peak | fan edge [d] |",
        "|---|---|---|---|---|---|",
        *[r for _, r in sorted(rows)],
        "",
        *ratios,
        f"![regime map]({link})",
        "",
    ]


def regime_map_figure(pts: dict, png: Path) -> Path:
    """The regime map's figure.

    Parameters
    ----------
    pts : method -> [(regime number, RMS [d], RMS [half widths]), ...] (NaN where a method
        has none)
    png : the figure to write

    Returns
    -------
    pathlib.Path
        ``png``
    """
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for k, (m, p) in enumerate(pts.items()):
        p = sorted((x for x in p if x[1] is not None and math.isfinite(x[1])), key=lambda x: x[0])
        if not p:
            continue
        axes[0].plot([x[0] for x in p], [x[1] for x in p], "o-", color=f"C{k}", label=m)
        hw = [(x[0], x[2]) for x in p if x[2] is not None and math.isfinite(x[2])]
        if hw:
            axes[1].plot(*zip(*hw), "o-", color=f"C{k}", label=m)
    for ax, lab in zip(axes, ("FCB RMS error [d]", "FCB RMS error [half width]")):
        ax.axvspan(0.4, 0.65, color="k", alpha=0.08)
        ax.set_xlabel("regime number: channel / half width at mid height")
        ax.set_ylabel(lab)
    axes[0].legend(fontsize=8)
    axes[0].set_title("grey: the thesis's silo (Table 3.6: 0.52 at 300 mm)", fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return png


def rate_ratios(reports: list[Path]) -> list[str]:
    """Each ``<x>-eccentric`` / ``<x>-concentric`` pair's discharge-rate ratio (mean of the runs'
    steady bulk rates) beside the thesis's 1.07 (§3.10).

    Parameters
    ----------
    reports : each scenario's ``scorecard.md``

    Returns
    -------
    list of str
    """
    from analysis.validation.regime import THESIS_RATE_RATIO_ECC_CONC

    rates = {}
    for rep in reports:
        js = rep.with_suffix(".json")
        if js.exists():
            card = json.loads(js.read_text())
            r = [x["rate_m2_per_s"] for x in card.get("regime", []) if x.get("rate_m2_per_s")]
            if r:
                rates[card["scenario"]] = (float(np.mean(r)), len(r))
    out = []
    for name, (ecc, n) in sorted(rates.items()):
        if name.endswith("-eccentric") and not name.endswith("half-eccentric"):
            conc = rates.get(name[: -len("eccentric")] + "concentric")
            if conc:
                out.append(
                    f"Discharge-rate ratio {name} / {name[: -len('eccentric')]}concentric: "
                    f"{ecc / conc[0]:.2f} ({n} and {conc[1]} runs; the thesis's "
                    f"model silo: {THESIS_RATE_RATIO_ECC_CONC:.2f}, §3.10)."
                )
    return out + ([""] if out else [])


def _fcb_section(rep: Report, agg: Aggregate) -> None:
    """The FCB methods' RMS error against each truth definition, their intervals and per-level errors."""
    rep.section(
        "FCB: RMS error over the levels against each truth definition",
        "In particle diameters (and as a fraction of the half width); bias > 0: too wide. "
        "'answered': the share of levels and sides with an estimate.",
    )
    rows = []
    for m, defs in agg.fcb.items():
        for defn in DEFINITIONS:
            st = defs[defn]
            rows.append(
                [
                    m,
                    defn,
                    _ms(st.rms_d, ".1f"),
                    _ms(st.rms_half_width, ".2f"),
                    _ms(st.bias_d, "+.1f"),
                    _ms(st.answered, ".2f"),
                ]
            )
    inv = agg.inverse_fcb or {}
    for defn in DEFINITIONS:
        if defn in inv:
            rows.append(["stream-tube fan edge", defn, _ms(inv[defn].rms_d, ".1f"), "-", "-", "-"])
    rep.table(["method", "truth", "RMS [d]", "RMS [half width]", "bias [d]", "answered"], rows)
    interval_table(rep, agg)
    level_table(rep, agg.fcb_per_level)
    level_figure(rep, agg.fcb_per_level)


def _models_section(rep: Report, agg: Aggregate, runs: int) -> None:
    """Dilation, the kinematic constant, the engineering model, the inverse analysis and the
    early-time planar FCB, over ``runs`` repeats."""
    degenerate = agg.inverse_degenerate_runs
    rep.section("Dilation, kinematic constant, engineering model, inverse analysis")
    rep.table(
        ["quantity", "inferred", "truth", "error"],
        [
            [
                "dilation psi Eq. (3.11), inverted-V FCB",
                _ms(agg.dilation_inferred, ".3f"),
                _ms(agg.dilation_truth, ".3f"),
                _ms(agg.dilation_error, "+.3f"),
            ],
            [
                "B, engineering-model fit [mm]",
                _ms(agg.B_fit_m, ".1f", 1000),
                _ms(agg.B_truth_m, ".1f", 1000),
                _ms(agg.B_fit_rel_error, "+.2f") + " (relative)",
            ],
            [
                "B, centre-line method [mm]",
                _ms(agg.B_centre_line_m, ".1f", 1000),
                _ms(agg.B_truth_m, ".1f", 1000),
                _ms(agg.B_centre_line_rel_error, "+.2f") + " (relative)",
            ],
            [
                "engineering model, residence-time RMS [s]",
                _ms(agg.rms_s, ".2f"),
                "-",
                _ms(agg.rms_share, ".2f") + " of the discharge time",
            ],
            [
                "stream tubes, speeds a third of the way up (RMS / peak truth speed): all tubes",
                "-",
                "-",
                _ms(agg.inverse_speed_rel_rms, ".2f") + _degenerate(degenerate, runs),
            ],
            [
                "stream tubes, the same over the central half of the tubes",
                "-",
                "-",
                _ms(agg.inverse_speed_rel_rms_core, ".2f") + _degenerate(degenerate, runs),
            ],
        ],
    )
    _posterior_rows(rep, agg.posterior)
    early = agg.inverse_early
    if early:
        rep.md += [
            "The thesis's time-dependent FCB Eqs. (7.16)-(7.17), carried to planar data "
            "(`analysis/inverse/planar_fcb.py`), at two early times, RMS error [d] against "
            "the truth FCB of that moment:",
            "",
        ]
        rep.table(
            ["time (share of the discharge)"] + list(DEFINITIONS) + ["runs"],
            [
                [k] + [_ms(v.rms_d.get(defn), ".1f") for defn in DEFINITIONS] + [v.runs]
                for k, v in early.items()
            ],
        )


def _share(c: PooledCoverage) -> str:
    """``covered of n (share)``; ``-`` where nothing was scored."""
    return f"{c.covered} of {c.n} ({c.covered / c.n:.2f})" if c.n else "-"


def _posterior_rows(rep: Report, post: PosteriorAggregate | None) -> None:
    """The Bayesian inversion's coverage (``silo validate --posterior``; issue 14 items 3-4)."""
    if not post:
        return
    rep.md += [
        "The Bayesian kinematic inversion (`--posterior`, "
        "`analysis/validation/posterior_score.py`): B(z) = B0 (1 + g z) and h_t sampled, "
        f"{post.runs} run(s); the share of the truth inside its 90 % bands:",
        "",
    ]
    rep.table(
        ["quantity", "posterior median (mean over runs)", "truth in the 90 % band"],
        [
            [
                "B(z), the simulator's B per field row between the marker levels",
                "-",
                _share(post.B),
            ],
            ["B0 [mm]", _ms(post.B0_m, ".2f", 1000), "-"],
            ["g [1/m]", _ms(post.B_growth_per_m, ".2f"), "-"],
            ["h_t [mm]", _ms(post.top_layer_m, ".1f", 1000), "-"],
            ["model discrepancy [s]", _ms(post.discrepancy_s, ".2f"), "-"],
            ["the chain's acceptance (0.2-0.5 healthy)", _ms(post.acceptance, ".2f"), "-"],
            [
                "FCB, 1 % of the axis speed, against the truth's relative-speed FCB",
                "-",
                _share(post.fcb),
            ],
        ],
    )


def _adaptive_section(
    rep: Report, adaptive: AdaptiveScores | None, scores: list[RunScore]
) -> SeedingComparison | None:
    """The adaptive template against the standard one; returns the comparison the scorecard
    JSON keeps (None without an adaptive template)."""
    if not adaptive:
        return None
    comparison = compare_seeding(scores, adaptive)
    render_seeding(rep, comparison)
    return comparison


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
                    [_ms(std.rms_d, ".1f"), _ms(std.answered, ".2f")]
                    if std is not None
                    else ["-", "-"]
                )
                + [_ms(ad.rms_d, ".1f"), _ms(ad.answered, ".2f")]
                + [_pct(c.gain[key]) + ("" if c.comparable.get(key, True) else " (fewer answers)")]
                + [_dense_cell(c.dense[f].get(m, {}).get(defn)) for f in factors]
                + ([_pct(c.bound[key])] if factors else [])
            )
    rep.table(
        ["method", "truth", "standard [d]", "answered", "adaptive [d]", "answered", "gain"]
        + [f"{f}x markers [d] (answered)" for f in factors]
        + (["bound"] if factors else []),
        rows,
    )
    rep.md += [_seeding_verdict(c), ""]


def _pct(share: float) -> str:
    """``+12 %`` of a share; ``-`` where there is none."""
    return fmt(100 * share, "+.0f") + " %" if math.isfinite(share) else "-"


def _dense_cell(st: TemplateScore | None) -> str:
    """``RMS (answered)`` on a dense template; ``-`` for a method not scored there (the CoV
    peak needs the pooled repeats)."""
    return f"{_ms(st.rms_d, '.1f')} ({_ms(st.answered, '.2f')})" if st else "-"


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
    return (
        text + ". An RMS over few answered levels is not comparable with one over all of "
        "them: read each gain with its 'answered' columns (denser markers leave the jump rule "
        "without a jump of a third of the discharge between neighbours)."
    )
