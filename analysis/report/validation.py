"""The validation report of one scenario: the scorecard as markdown, PNG figures and JSON.

Fields of ``scorecard.json``: ``scenario``, ``seeds``, ``measurement`` (the model applied),
``timing`` (wall times, parallel efficiency), ``aggregate`` (means and spreads over the
repeats, :class:`analysis.validation.ensemble.Aggregate`), ``runs`` (every run's scores,
:class:`analysis.validation.records.RunScore`), ``adaptive`` (the adaptive template against
the standard one on the same runs, :class:`analysis.validation.seeding.SeedingComparison`).
"""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from analysis.report.combined import degenerate_note
from analysis.report.seeding import render_seeding
from analysis.report.thresholds import threshold_section
from analysis.report.tools import Report, fmt, mean_sd
from analysis.report.validation_figures import (
    compute_run_figures,
    error_bar_figure,
    level_figure,
    render_run_figures,
)
from analysis.validation.ensemble import (
    Aggregate,
    PooledCoverage,
    PosteriorAggregate,
    Stats,
    aggregate,
    stats,
)
from analysis.validation.records import AdaptiveScores, RunScore
from analysis.validation.seeding import SeedingComparison, compare_seeding
from analysis.validation.thresholds import scenario_thresholds
from analysis.validation.truth_extract import WINDOW
from silo_io.mcap_contract import FCB_DEFINITIONS

DEFINITIONS = FCB_DEFINITIONS  # the truth definitions of the MCAP contract

#: How the scorecard's timing line begins: the one line of a section that differs between
#: two validations of the same runs (:func:`silo.validation_docs.check_docs` skips it).
TIMING_LINE = "Wall time "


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
        f"{TIMING_LINE}{timing['wall_s']:.0f} s (simulation {timing['simulate_wall_s']:.0f} s; "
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
    thresholds = scenario_thresholds(scores)
    threshold_section(rep, thresholds)
    render_fcb_scores(rep, agg, scenario.geometry.width_m / 2 / d)
    render_model_scores(rep, agg, len(scores))
    adaptive_json = _adaptive_section(rep, adaptive, scores)
    render_run_figures(rep, compute_run_figures(run_dirs[0], scores[0]))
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
        "thresholds": thresholds,
    }
    return rep.write("scorecard")  # scorecard.md and scorecard.json


#: the coverage an interval must reach to be called calibrated (issue 14 item 4)
COVERAGE_TARGET = (0.8, 0.95)


def interval_table(rep: Report, agg: Aggregate, half_width_d: float = math.nan) -> None:
    """The FCB intervals' coverage of the truth, pooled over levels, sides and repeats, and their
    mean width (issue 14 items 2 and 4; :mod:`analysis.methods.intervals`). An interval whose
    mean width is at least the half width says little about where the boundary is, whatever
    its coverage: its verdict says so.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    agg : the aggregate
    half_width_d : the axis-to-wall distance [particle diameters] (NaN: not compared)
    """
    lo, hi = COVERAGE_TARGET
    rep.section(
        "FCB intervals: how often they hold the truth",
        "Each method's stated interval (the jump rule's bracketing rings; for the inverted V "
        "and the CoV peak a 90 % bootstrap over markers; for the stream-tube fan's edges a "
        "90 % interval linearised at the fit, or with `--fan-bootstrap N` a bootstrap over "
        "markers of N refits: the interval column names which) against each truth "
        "definition: the share of "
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
            if defs[defn].interval_width_d.mean >= half_width_d:  # NaN: False
                ok += ", wider than the half width"
            rows.append(
                [
                    m,
                    c.interval,
                    defn,
                    f"{share:.2f} ({c.covered}/{c.n})" if c.n else "-",
                    mean_sd(defs[defn].interval_width_d, ".1f"),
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
            row.append(mean_sd(Stats(e.mean_d[i[0]], e.sd_d[i[0]], 0), "+.1f") if i else "-")
        rows.append(row)
    rep.table(["z [m]", "side"] + methods, rows)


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


def render_fcb_scores(rep: Report, agg: Aggregate, half_width_d: float = math.nan) -> None:
    """The FCB methods' RMS error against each truth definition, their intervals and
    per-level errors, from ``agg`` alone.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    agg : the aggregate
    half_width_d : the axis-to-wall distance [particle diameters], for :func:`interval_table`
    """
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
                    mean_sd(st.rms_d, ".1f"),
                    mean_sd(st.rms_half_width, ".2f"),
                    mean_sd(st.bias_d, "+.1f"),
                    mean_sd(st.answered, ".2f"),
                ]
            )
    inv = agg.inverse_fcb or {}
    for defn in DEFINITIONS:
        if defn in inv:
            rows.append(
                ["stream-tube fan edge", defn, mean_sd(inv[defn].rms_d, ".1f"), "-", "-", "-"]
            )
    rep.table(["method", "truth", "RMS [d]", "RMS [half width]", "bias [d]", "answered"], rows)
    interval_table(rep, agg, half_width_d)
    level_table(rep, agg.fcb_per_level)
    level_figure(rep, agg.fcb_per_level)


def render_model_scores(rep: Report, agg: Aggregate, runs: int) -> None:
    """Dilation, the kinematic constant, the engineering model, the inverse analysis and the
    early-time planar FCB, from ``agg`` alone.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    agg : the aggregate
    runs : the repeats it is over
    """
    degenerate = agg.inverse_degenerate_runs
    rep.section("Dilation, kinematic constant, engineering model, inverse analysis")
    held = {k: _share(c) for k, c in agg.B_coverage.items()}
    rep.table(
        ["quantity", "inferred", "truth", "error", "truth in its 95 % interval (runs)"],
        [
            [
                "dilation psi Eq. (3.11), inverted-V FCB",
                mean_sd(agg.dilation_inferred, ".3f"),
                mean_sd(agg.dilation_truth, ".3f"),
                mean_sd(agg.dilation_error, "+.3f"),
                "-",
            ],
            [
                "B, engineering-model fit [mm]",
                mean_sd(agg.B_fit_m, ".1f", 1000),
                mean_sd(agg.B_truth_m, ".1f", 1000),
                mean_sd(agg.B_fit_rel_error, "+.2f") + " (relative)",
                held.get("engineering-model fit", "-"),
            ],
            [
                "B, centre-line method [mm]",
                mean_sd(agg.B_centre_line_m, ".1f", 1000),
                mean_sd(agg.B_truth_m, ".1f", 1000),
                mean_sd(agg.B_centre_line_rel_error, "+.2f") + " (relative)",
                held.get("centre-line method", "-"),
            ],
            [
                "engineering model, residence-time RMS [s]",
                mean_sd(agg.rms_s, ".2f"),
                "-",
                mean_sd(agg.rms_share, ".2f") + " of the discharge time",
                "-",
            ],
            [
                "stream tubes, speeds a third of the way up (RMS / peak truth speed): all tubes",
                "-",
                "-",
                mean_sd(agg.inverse_speed_rel_rms, ".2f") + degenerate_note(degenerate, runs),
                "-",
            ],
            [
                "stream tubes, the same over the central half of the tubes",
                "-",
                "-",
                mean_sd(agg.inverse_speed_rel_rms_core, ".2f") + degenerate_note(degenerate, runs),
                "-",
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
                [k] + [mean_sd(v.rms_d.get(defn), ".1f") for defn in DEFINITIONS] + [v.runs]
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
            ["B0 [mm]", mean_sd(post.B0_m, ".2f", 1000), "-"],
            ["g [1/m]", mean_sd(post.B_growth_per_m, ".2f"), "-"],
            ["h_t [mm]", mean_sd(post.top_layer_m, ".1f", 1000), "-"],
            ["model discrepancy [s]", mean_sd(post.discrepancy_s, ".2f"), "-"],
            ["the chain's acceptance (0.2-0.5 healthy)", mean_sd(post.acceptance, ".2f"), "-"],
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
