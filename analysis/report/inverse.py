"""Report section: the inverse analysis of chapter 8 on Table 8.1, beside the thesis's numbers
(Tables 8.2-8.4, Eq. (8.17), Eq. (8.20), Eqs. (8.24)-(8.27)), with figures in the manner of Figs 8.3-8.15;
and the stream-tube formulation on the same data."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from analysis.core.geometry import HalfCylinderGeometry
from analysis.inverse.residence_field import ResidenceField
from analysis.inverse.single_path import (
    InverseError,
    fcb_at_time,
    fully_developed_check,
    fully_developed_fcb,
    influx,
    velocity_profile,
)
from analysis.inverse.stream_tubes import StreamTubeError, fit_stream_tubes
from analysis.report.inverse_figures import fcb_figures, fields_figure, level6_figures
from analysis.report.inverse_prose import why_ours_differ
from analysis.report.tools import Report, fmt
from analysis.thesis.loaders import load_table_3_6
from analysis.thesis.tables import load_inverse_table, load_table_8_1, thesis_facts

#: Eq. (8.23): stationary times at level 6 for r0 = 10 ... 150 mm [s]
T_S_8_23 = [0, 0, 0, 0, 0, 0, 4, 6, 8, 10, 12, 14, 16, 18, 20]
#: 8.5.1-8.5.2: measured Q_exit and Q_cone at 10 s and 20 s [m^3] (mm^3 in the text)
VOLUMES = {10: (4.97e-3, 2.65e-3), 20: (9.94e-3, 5.90e-3)}
#: 8.5.1-8.5.2: the start r0 [m] the thesis chose at 10 s and 20 s
THESIS_CHOICE_M = {10: 0.100, 20: 0.150}


@dataclass(frozen=True)
class TimeScan:
    """The time-dependent FCB at one time (Tables 8.2-8.3): the trial scan of both variants.

    Attributes
    ----------
    T_s : the time [s]; ``top``: the level the path starts on; ``zn``: its nodes' heights [m]
    trials : (n,) trial starts r0 [m] (the thesis table's)
    thesis : the thesis's table (:func:`~analysis.thesis.tables.load_inverse_table`)
    thesis_choice_m : the thesis's chosen start [m]
    results : variant name -> :func:`~analysis.inverse.single_path.fcb_at_time`'s result
    failures : one line per variant that failed
    """

    T_s: int
    top: int
    zn: np.ndarray
    trials: np.ndarray
    thesis: dict
    thesis_choice_m: float
    results: dict
    failures: list


@dataclass(frozen=True)
class Level6:
    """The level-6 velocity profile at 20 s and its influx checks: Eqs. (7.18)-(7.20) and
    Eqs. (8.24)-(8.27).

    Attributes
    ----------
    r0_m : (15,) starts [m]; ``profiles``: field mode -> (speeds [m/s], path fits)
    failures : one line per field whose profile failed
    r6_m : time [s] -> the chosen FCB's radius at level 6 [m]
    influx : field mode -> :class:`~analysis.inverse.single_path.InfluxCheck` of the whole
        profile; ``fully_developed``: field mode -> the criterion Eq. (7.20) over the times
    """

    r0_m: np.ndarray
    profiles: dict
    failures: list
    r6_m: dict
    influx: dict
    fully_developed: dict


@dataclass(frozen=True)
class InverseSection:
    """Chapter 8 on Table 8.1, computed once; :func:`render_inverse` writes it from this alone.

    Attributes
    ----------
    geometry : the model silo's half cylinder; ``fields``: mode -> the residence field
    t81 : Table 8.1; ``q_exit_m3_s``: the concentric discharge rate [m^3/s]
    scans : time [s] -> :class:`TimeScan`; ``level6``: :class:`Level6`
    axis_speed_m_s : level -> the speed 10 mm from the axis [m/s] (NaN where the fit failed)
    stream_tubes : the fan (:class:`~analysis.inverse.stream_tubes.StreamTubeFit`) or None,
        with ``stream_tube_error`` the reason
    B_kinematic_m : the kinematic B [m] Fig. 8.15's comparison draws (None: not drawn)
    """

    geometry: object
    fields: dict
    t81: dict
    q_exit_m3_s: float
    scans: dict
    level6: Level6
    axis_speed_m_s: dict
    stream_tubes: object
    stream_tube_error: str | None
    B_kinematic_m: float | None

    def numbers(self) -> dict[str, Any]:
        """``report.json``'s ``inverse`` entry (its keys as before the section was split).

        Returns
        -------
        dict
            JSON-able: the fits' numbers keyed as the report's readers expect
        """
        out = {}
        for T, sc in self.scans.items():
            out[f"fcb_{T}s"] = _fcb_summary(sc.results)
            out[f"thesis_{T}s"] = _thesis_summary(sc)
        for mode, fd in self.level6.fully_developed.items():
            out[f"fully_developed_{mode}"] = fd
        for mode, chk in self.level6.influx.items():
            out[f"influx_{mode}"] = dataclasses.asdict(chk) | {
                "v_m_s": self.level6.profiles[mode][0]
            }
        out["axis_speed_m_s"] = self.axis_speed_m_s
        if self.stream_tubes is not None:
            st = self.stream_tubes
            out["stream_tubes"] = {
                "z_m": st.z_m,
                "fcb_m": st.fcb_m["radial"],
                "speed_m_s": st.speed_m_s,
                "mid_m": st.mid_m,
            }
        return out


def compute_inverse(B_kinematic_m: float | None = None) -> InverseSection:
    """Chapter 8 on Table 8.1 (half cylinder): every fit the section reports.

    Parameters
    ----------
    B_kinematic_m : the kinematic B [m] Fig. 8.15's comparison draws (None: not drawn)

    Returns
    -------
    InverseSection
    """
    ms = thesis_facts()["model_silo"]
    g = HalfCylinderGeometry(ms["radius_m"], ms["outlet_diameter_m"])
    t81 = load_table_8_1()
    T_tot = ms["discharge_time_bdc_mean_s"]
    fields = {
        mode: ResidenceField.from_grid(t81["z_m"], t81["r_m"], t81["residence_s"], T_tot, mode=mode)
        for mode in ("bilinear", "jump")
    }
    kw = dict(
        dilation=ms["dilation"],
        fill_height_m=ms["fill_height_m"],
        repose_deg=ms["angle_of_repose_deg"],
    )
    scans = {T: _scan(g, fields, kw, T, *vols) for T, vols in VOLUMES.items()}
    q_exit = ms["discharge_rate_concentric_m3_s"]
    st, st_error = None, None
    try:
        # stream tubes on the same data (steady core, no stationary times)
        st = fit_stream_tubes(g, fields["jump"], q_exit / (1 - ms["dilation"]), n_tubes=5)
    except StreamTubeError as exc:
        st_error = str(exc)
    return InverseSection(
        geometry=g,
        fields=fields,
        t81=t81,
        q_exit_m3_s=q_exit,
        scans=scans,
        level6=_level6(g, fields, ms, scans),
        axis_speed_m_s=_axis_speeds(g, fields),
        stream_tubes=st,
        stream_tube_error=st_error,
        B_kinematic_m=B_kinematic_m,
    )


def inverse_section(rep: Report, B_kinematic_m: float | None = None) -> InverseSection:
    """Compute (:func:`compute_inverse`) and write (:func:`render_inverse`) chapter 8 on Table
    8.1; the numbers are kept in ``rep.numbers["inverse"]``.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    B_kinematic_m : as :func:`compute_inverse`

    Returns
    -------
    InverseSection
    """
    result = compute_inverse(B_kinematic_m)
    render_inverse(rep, result)
    rep.numbers["inverse"] = result.numbers()
    return result


def render_inverse(rep: Report, result: InverseSection) -> None:
    """The section's text, tables and figures from ``result`` alone.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    result : the section's result
    """
    numbers = result.numbers()
    rep.section(
        "Inverse analysis (Chapters 7-8) on Table 8.1",
        "The single-path formulation in its dimensionally consistent form "
        "(`analysis/inverse/single_path.py`): w = c/r on each straight segment. Two "
        "variants: **to the outlet** (the path ends at the outlet, so the totals are "
        "the full residence times: n residuals for n unknowns, the default) and "
        "**thesis** (the path ends at level 1, as Eq. (8.7): one unknown more than "
        "residuals, so least squares, like the thesis's GRG, returns the solution "
        "nearest its start). Q_flow inside the FCB: the path's surface of revolution, "
        "closed above its top node by a straight line to the crater's rim (an "
        "assumption: the thesis's §8.8 integrates an FCB profile it does not print).",
    )
    for sc in result.scans.values():
        _render_scan(rep, sc, numbers)
    _render_level6(rep, result, numbers)
    _render_axis_speeds(rep, result.axis_speed_m_s)
    fields_figure(rep, result.fields, result.t81)
    _render_stream_tubes(rep, result)
    why_ours_differ(rep, numbers, result.q_exit_m3_s)


def _scan(g, fields: dict, kw: dict, T: int, q_exit, q_cone) -> TimeScan:
    """One time's trial scan of its thesis table, both path variants."""
    top = 7 if T == 10 else 6
    zn = np.arange(top, 0, -1) / 10
    tt = load_inverse_table("8.2" if T == 10 else "8.3")
    trials = tt["r0_m"]
    res, failures = {}, []
    for mode_name, to_outlet in (("to the outlet", True), ("thesis", False)):
        try:
            res[mode_name] = fcb_at_time(
                g,
                fields["bilinear"],
                zn,
                trials,
                q_exit_m3=q_exit,
                q_cone_m3=q_cone,
                constrained=to_outlet,
                to_outlet=to_outlet,
                **kw,
            )
        except InverseError as exc:
            failures.append(f"{T} s, {mode_name}: {exc}")
    return TimeScan(T, top, zn, trials, tt, THESIS_CHOICE_M[T], res, failures)


def _thesis_summary(sc: TimeScan) -> dict:
    """The thesis's trials and its chosen start's radii, for the closing reasons."""
    i_choice = int(np.argmin(np.abs(np.asarray(sc.trials) - sc.thesis_choice_m)))
    return {
        "r0_m": np.asarray(sc.trials, float),
        "v_z0": sc.thesis["optimum"][:, 0],
        "F": sc.thesis["optimum_F"],
        "chosen_r0_m": sc.thesis_choice_m,
        "chosen_r_m": sc.thesis["optimum"][i_choice, 1 : len(sc.zn)],
    }


def _render_scan(rep: Report, sc: TimeScan, numbers: dict) -> None:
    """One time's trial table, its chosen start and its figures."""
    T, top, zn = sc.T_s, sc.top, sc.zn
    rep.md += sc.failures
    rows = _trial_rows(sc.results, sc.trials, sc.thesis, zn)
    rep.md += [
        f"**FCB at {T} s** (start at level {top}; thesis Table 8.{2 if T == 10 else 3}; "
        f"radii at levels {top - 1}..1 [mm], v_z0 [mm/s], F [s^2], dQ/Q_exit Eq. (8.16)):",
        "",
    ]
    header = ["r0", "thesis v_z0", "thesis radii", "thesis F"]
    for name in sc.results:
        header += [f"{name}: v_z0", "radii", "F", "dQ/Q"]
    rep.table(header, rows)
    summary = numbers[f"fcb_{T}s"]
    rep.md += [
        f"Chosen start (smallest |dQ|): thesis {sc.thesis_choice_m * 1000:.0f} mm; "
        + "; ".join(
            f"{n}: {fmt(v['chosen_r0_m'], '.0f', 1000)} mm (dQ/Q {v['chosen_dq']:+.3f})"
            for n, v in summary.items()
        )
        + (
            f"; one constrained solve (SLSQP, dQ = 0): r0 = "
            f"{fmt(summary['to the outlet']['constrained_r_m'][0], '.1f', 1000)} mm."
            if "constrained_r_m" in summary.get("to the outlet", {})
            else ""
        ),
        "",
    ]
    fcb_figures(rep, T, sc.results, sc.trials, sc.thesis, zn, sc.thesis_choice_m)


def _trial_rows(res: dict, trials, tt: dict, zn) -> list[list[str]]:
    """The trial table's rows: the thesis's optimum beside each variant's fit per trial."""
    rows = []
    for i, r0 in enumerate(trials):
        row = [
            fmt(r0, ".0f", 1000),
            fmt(tt["optimum"][i, 0], ".1f", 1000),
            " ".join(fmt(x, ".1f", 1000) for x in tt["optimum"][i, 1:]),
            fmt(tt["optimum_F"][i], ".1f"),
        ]
        for name in res:
            _, p, dq = res[name].trials[i]
            row += [
                fmt(p.v_z0, ".1f", 1000),
                " ".join(fmt(x, ".1f", 1000) for x in p.r_m[1 : len(zn)]),
                fmt(p.F, ".2g"),
                fmt(dq, "+.3f"),
            ]
        rows.append(row)
    return rows


def _fcb_summary(res: dict) -> dict:
    """Each variant's chosen start (and constrained solve) as numbers."""
    summary = {}
    for name, r in res.items():
        summary[name] = {
            "trial_r0_m": np.array([t[0] for t in r.trials], float),
            "trial_v_z0": np.array([t[1].v_z0 for t in r.trials], float),
            "trial_F": np.array([t[1].F for t in r.trials], float),
            "trial_dq": np.array([t[2] for t in r.trials], float),
            "chosen_r0_m": r.chosen[0],
            "chosen_dq": r.chosen[2],
            "chosen_v_z0": r.chosen[1].v_z0,
            "chosen_r_m": r.chosen[1].r_m,
        }
        if r.constrained is not None:
            summary[name] |= {
                "constrained_r_m": r.constrained.r_m,
                "constrained_v_z0": r.constrained.v_z0,
                "constrained_dq": r.constrained_dq,
            }
    return summary


def _level6(g, fields: dict, ms: dict, scans: dict) -> Level6:
    """The level-6 velocity profile at 20 s, its influx and the fully developed check
    Eqs. (7.18)-(7.20) and Eqs. (8.24)-(8.27)."""
    r0 = np.arange(10, 151, 10) / 1000
    profiles, failures = {}, []
    for mode, f in fields.items():
        try:
            profiles[mode] = velocity_profile(g, f, np.arange(6, 0, -1) / 10, r0, T_S_8_23)
        except InverseError as exc:
            failures.append(f"velocity profile ({mode} field): {exc}")
    q_exit = ms["discharge_rate_concentric_m3_s"]
    # Eqs. (7.18)-(7.20): the influx through level 6 inside the 10 s and the 20 s FCB (10 s: the
    # profile up to that FCB's level-6 radius), the first within eps_q is the fully developed
    r6 = {}
    for T, sc in scans.items():
        if "to the outlet" in sc.results:
            r6[T] = float(sc.results["to the outlet"].chosen[1].r_m[sc.top - 6])  # level 6
    fully = {}
    for mode, (v, _) in profiles.items():
        flux = {
            T: influx(g, r0[r0 <= r + 1e-9], v[r0 <= r + 1e-9])
            for T, r in r6.items()
            if (r0 <= r + 1e-9).any()
        }
        fully[mode] = fully_developed_fcb(flux, ms["dilation"], q_exit)
    checks = {
        mode: fully_developed_check(influx(g, r0, v), ms["dilation"], q_exit)
        for mode, (v, _) in profiles.items()
    }
    return Level6(r0, profiles, failures, r6, checks, fully)


def _render_level6(rep: Report, result: InverseSection, numbers: dict) -> None:
    """The level-6 table, the influx criterion's lines and the figures."""
    l6 = result.level6
    rep.md += l6.failures
    rows = [["thesis Eqs. (8.24)-(8.27)", "21.4 ... 7.7", "5.83e5", "4.80e5", "3.4 %"]]
    for mode, (v, _) in l6.profiles.items():
        chk = l6.influx[mode]
        rows.append(
            [
                f"ours, {mode} field",
                f"{v[0] * 1000:.1f} ... {v[-1] * 1000:.1f}",
                f"{chk.q_influx_m3_s * 1e9:.3g}",
                f"{chk.q1_m3_s * 1e9:.3g}",
                f"{100 * chk.relative_difference:.1f} %",
            ]
        )
    rep.md += [
        "**Level 6 at 20 s** (starts r0 = 10-150 mm, stationary times Eq. (8.23)): velocity "
        "[mm/s], influx Eq. (8.25) and after dilation Eq. (8.26) [mm^3/s], difference from "
        f"q_exit = {result.q_exit_m3_s * 1e9:.2e} mm^3/s Eq. (8.27):".replace("e+0", "e"),
        "",
    ]
    rep.table(
        ["", "v_z0 from the axis out", "q", "q_1 = (1 - psi) q", "|q_1 - q_exit| / q_exit"], rows
    )
    for mode in l6.profiles:
        fd = l6.fully_developed.get(mode)
        if fd:
            rep.md.append(
                f"Influx criterion Eq. (7.20), eps_q = {fd.eps_q:.0%}, {mode} field: "
                + ", ".join(
                    f"{t} s inside r = {1000 * l6.r6_m[t]:.0f} mm: "
                    f"{100 * c.relative_difference:.1f} %"
                    for t, c in fd.checks.items()
                )
                + (
                    f"; fully developed at {fd.time_s} s (thesis: 20 s)."
                    if fd.time_s
                    else "; no time qualifies (thesis: 20 s)."
                )
            )
    rep.md.append("")
    level6_figures(
        rep,
        result.geometry,
        l6.profiles,
        l6.r0_m,
        result.q_exit_m3_s,
        result.B_kinematic_m,
    )


def _axis_speeds(g, fields: dict) -> dict:
    """Speeds 10 mm from the axis at levels 6, 4 and 3 (Figs 8.14b-c) [m/s]."""
    axis = {}
    for lv in (6, 4, 3):
        try:
            v, _ = velocity_profile(g, fields["bilinear"], np.arange(lv, 0, -1) / 10, [0.01])
            axis[lv] = float(v[0])
        except InverseError:
            axis[lv] = math.nan
    return axis


def _render_axis_speeds(rep: Report, axis: dict) -> None:
    rep.md += [
        "Speed 10 mm from the axis: "
        + ", ".join(f"level {lv}: {fmt(v, '.1f', 1000)} mm/s" for lv, v in axis.items())
        + " (thesis 8.7.1: 21.2, 26.3, 35.1 mm/s at levels 6, 4, 3).",
        "",
    ]


def _render_stream_tubes(rep: Report, result: InverseSection) -> None:
    """The stream-tube fan on Table 8.1 against Table 3.6."""
    st = result.stream_tubes
    if st is None:
        rep.md.append(f"Stream tubes on Table 8.1: {result.stream_tube_error}")
        return
    t36 = load_table_3_6()
    rows = [
        [
            f"{z:.1f}",
            fmt(f, ".0f", 1000),
            fmt(t36["concentric_m"][k], ".1f", 1000) if k < len(t36["z_m"]) else "-",
        ]
        for k, (z, f) in enumerate(zip(st.z_m, st.fcb_m["radial"]))
    ]
    rep.md += [
        "**Stream tubes** (`analysis/inverse/stream_tubes.py`; 5 tubes carrying "
        "q_exit / (1 - psi), jump-preserving field, no stationary times): the fan's "
        "edge, the steady core's FCB, against Table 3.6 [mm]:",
        "",
    ]
    rep.table(["z [m]", "fan edge", "Table 3.6"], rows)
    with rep.figure(
        "inverse_stream_tubes.png",
        "Stream-tube fan fitted to Table 8.1, with "
        "the measured fully developed FCB (Table 3.6; cf. Fig. 8.11)",
        size=(5.5, 6),
    ) as (fig, ax):
        for j in range(st.streamlines_m.shape[1]):
            ax.plot(
                1000 * np.concatenate([[0.0], st.streamlines_m[:, j]]),
                np.concatenate([[0.0], st.z_m]),
                "C0-",
                lw=1,
            )
        ax.plot(1000 * t36["concentric_m"], t36["z_m"], "ks", label="Table 3.6")
        ax.set_xlabel("r [mm]")
        ax.set_ylabel("z [m]")
        ax.legend(fontsize=8)
