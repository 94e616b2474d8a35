"""The validation scorecard's figures: run 1's truth and inferred FCBs over its speed field, the
stream-tube fan's speeds against the truth, the synthetic experiment's residence times (the
run's numbers computed into one :class:`RunFigures` first, then drawn from it alone), and the
ensemble's error figures, drawn from the :class:`~analysis.validation.ensemble.Aggregate`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.report.tools import Report, fmt
from analysis.validation.ensemble import Aggregate
from analysis.validation.records import InverseScore, RunScore
from analysis.validation.truth_extract import speed_profile_truth, window_frames
from silo_io.mcap_contract import FCB_DEFINITIONS
from silo_io.residence_table import ResidenceTable
from silo_io.run_log import read_run

DEFINITIONS = FCB_DEFINITIONS

#: The methods drawn over the flow, with their marker and colour.
DRAWN = (("jump rule", "o", "C1"), ("inverted V", "^", "C3"), ("CoV peak", "d", "C6"))


@dataclass(frozen=True)
class RunFigures:
    """What run 1's figures draw.

    Attributes
    ----------
    speed_m_s : (nz, nx) the speed field averaged over the fully developed window [m/s]
        (None: the log has no field in the window)
    extent_m : (left, right, bottom, top) of the field, offsets from the outlet axis [m]
    score : the run's scores (truth and inferred FCBs [m], the fan)
    profile_x_m : offsets the truth speed profile is drawn at [m]
    profile_w_m_s : the truth's downward speed there, at the fan's profile height [m/s]
        (None: no fan, or no fields)
    table : the synthetic experiment
    """

    speed_m_s: np.ndarray | None
    extent_m: tuple
    score: RunScore
    profile_x_m: np.ndarray
    profile_w_m_s: np.ndarray | None
    table: ResidenceTable


def compute_run_figures(run_dir: str, score: RunScore) -> RunFigures:
    """Read run 1's log and compute what its figures draw.

    Parameters
    ----------
    run_dir : the run's directory
    score : the run's scores (with its ``table``)

    Returns
    -------
    RunFigures
    """
    log = read_run(Path(run_dir) / "run.mcap", particles=False, fields=True)
    axis, width = log.geometry["outlet_centre_m"], log.geometry["width_m"]
    frames = [i for i in window_frames(log) if i < len(log.fields)]
    speed, extent = None, (-axis, width - axis, 0.0, 0.0)
    if frames:
        speed = np.nanmean(
            [np.hypot(log.fields[i]["vx"], log.fields[i]["vz"]) for i in frames], axis=0
        )
        nz, nx = speed.shape
        cell = log.fields[frames[0]]["cell_m"]
        extent = (-axis, nx * cell - axis, 0.0, nz * cell)
    x = np.linspace(-axis, width - axis, 200)
    inv = score.inverse
    w = (
        speed_profile_truth(log, inv.z_profile_m, x)
        if inv is not None and inv.speed_m_s is not None and log.fields
        else None
    )
    return RunFigures(speed, extent, score, x, w, score.table)


def render_run_figures(rep: Report, f: RunFigures) -> None:
    """Run 1's three figures, from ``f`` alone.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    f : what they draw
    """
    _fcb_over_flow(rep, f)
    if f.profile_w_m_s is not None:
        _velocity_profile(rep, f.score.inverse, f.profile_x_m, f.profile_w_m_s)
    _residence_field(rep, f.table)


def _fcb_over_flow(rep: Report, f: RunFigures) -> None:
    """Run 1's truth FCBs and the inferred ones over the fully developed speed field."""
    with rep.figure(
        "fcb_over_flow.png",
        "Run 1: truth FCB (three definitions) and the inferred "
        "ones over the time-averaged speed field of the fully developed window",
        size=(7, 6),
    ) as (fig, ax):
        if f.speed_m_s is not None:
            im = ax.imshow(
                f.speed_m_s, origin="lower", extent=list(f.extent_m), cmap="viridis", aspect="auto"
            )
            fig.colorbar(im, ax=ax, label="speed [m/s]")
        fcb = f.score.fcb
        z = fcb.z_m
        for defn, st in zip(DEFINITIONS, ("w-", "w--", "w:")):
            tr = fcb.truth[defn]
            ax.plot(tr["left"], z, st, lw=1.5, label=f"truth: {defn}")
            ax.plot(tr["right"], z, st, lw=1.5)
        for m, mk, col in DRAWN:
            if m not in fcb.methods:
                continue
            est = fcb.methods[m]["displacement"].estimate_m
            n = len(z)
            ax.plot(-est[:n], z, mk, color=col, label=m)
            ax.plot(est[n : 2 * n], z, mk, color=col)
        ax.set_xlabel("offset from the outlet axis [m]")
        ax.set_ylabel("z [m]")
        ax.legend(fontsize=7, loc="upper right")


def _velocity_profile(rep: Report, inv: InverseScore, x: np.ndarray, w: np.ndarray) -> None:
    """The stream-tube fan's speeds against the truth profile at one height."""
    with rep.figure(
        "velocity_profile.png",
        f"Run 1: downward speed at z = "
        f"{inv.z_profile_m:.3f} m, the stream-tube fan's (one point per tube, "
        "at its middle) against the simulator's time-averaged profile over the "
        "fully developed window",
        size=(7, 4),
    ) as (fig, ax):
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


def _residence_field(rep: Report, table: ResidenceTable) -> None:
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
                _level_points(ax, per[m][defn], k, m)
            ax.axvline(0, color="k", lw=0.8)
            ax.set_title(defn.replace("_", " "), fontsize=10)
            ax.set_xlabel("error [particle diameters]")
        axes[0][0].set_ylabel("level height z [m]")
        axes[0][0].legend(fontsize=8)


def _level_points(ax, e, k: int, label: str) -> None:
    """One method's per-level errors (:class:`~analysis.validation.ensemble.LevelErrors`),
    left side filled, right open."""
    side = np.array(e.side)
    zz = np.asarray(e.z_m, float)
    # methods side by side: a small vertical shift, a share of the level spacing
    shift = 0.12 * k * (np.ptp(zz) / max(len(np.unique(zz)) - 1, 1))
    for sd_name, face in (("left", f"C{k}"), ("right", "none")):
        sel = side == sd_name
        ax.errorbar(
            np.asarray(e.mean_d)[sel],
            zz[sel] + shift,
            xerr=np.nan_to_num(np.asarray(e.sd_d)[sel]),
            fmt="o",
            color=f"C{k}",
            mfc=face,
            ms=5,
            capsize=2,
            label=label if sd_name == "left" else None,
        )
