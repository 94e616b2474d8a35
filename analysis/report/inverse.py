"""Report section: the inverse analysis of chapter 8 on Table 8.1, beside the thesis's numbers
(Tables 8.2-8.4, Eq. (8.17), Eq. (8.20), Eqs. (8.24)-(8.27)), with figures in the manner of Figs 8.3-8.15;
and the stream-tube formulation on the same data."""

from __future__ import annotations

import dataclasses
import math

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
from analysis.models.kinematic import velocity
from analysis.report.tools import Report, fmt
from analysis.thesis.loaders import load_table_3_6
from analysis.thesis.tables import load_inverse_table, load_table_8_1, thesis_facts

#: Eq. (8.23): stationary times at level 6 for r0 = 10 ... 150 mm [s]
T_S_8_23 = [0, 0, 0, 0, 0, 0, 4, 6, 8, 10, 12, 14, 16, 18, 20]
#: Eq. (8.24): the thesis's level-6 velocity profile [mm/s]
V_8_24 = [21.4, 21.4, 21.3, 21.3, 20.8, 20.1, 20.1, 19.6, 19.2, 18.8, 17.5, 15.8, 12.0, 9.4, 7.7]
#: 8.5.1-8.5.2: measured Q_exit and Q_cone at 10 s and 20 s [m^3] (mm^3 in the text)
VOLUMES = {10: (4.97e-3, 2.65e-3), 20: (9.94e-3, 5.90e-3)}


def inverse_section(rep: Report, B_kinematic_m: float | None = None) -> dict:
    """Chapter 8 on Table 8.1 (half cylinder); ``B_kinematic_m`` for Fig. 8.15's comparison."""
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
    numbers: dict = {}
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
    _fcb_at_times(rep, g, fields, kw, numbers)
    _level6(rep, g, fields, ms, numbers, B_kinematic_m)
    _axis_speeds(rep, g, fields, numbers)
    _fields_figure(rep, fields, t81)
    _stream_tubes(rep, g, fields, ms, numbers)
    _why_ours_differ(rep, numbers, ms["discharge_rate_concentric_m3_s"])
    rep.numbers["inverse"] = numbers
    return numbers


def _fcb_at_times(rep: Report, g, fields: dict, kw: dict, numbers: dict) -> None:
    """The time-dependent FCB at 10 s and 20 s (Tables 8.2-8.3), both path variants."""
    thesis_tables = {10: load_inverse_table("8.2"), 20: load_inverse_table("8.3")}
    thesis_choice = {10: 0.100, 20: 0.150}
    for T, (q_exit, q_cone) in VOLUMES.items():
        _fcb_at_time(rep, g, fields, kw, numbers, T, q_exit, q_cone, thesis_tables, thesis_choice)


def _fcb_at_time(
    rep: Report, g, fields, kw, numbers, T, q_exit, q_cone, thesis_tables, thesis_choice
) -> None:
    """One time's FCB (the trial scan of its thesis table), its table, figure and numbers."""
    top = 7 if T == 10 else 6
    zn = np.arange(top, 0, -1) / 10
    trials = thesis_tables[T]["r0_m"]
    res = {}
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
            rep.md.append(f"{T} s, {mode_name}: {exc}")
    tt = thesis_tables[T]
    rows = _trial_rows(res, trials, tt, zn)
    rep.md += [
        f"**FCB at {T} s** (start at level {top}; thesis Table 8.{2 if T == 10 else 3}; "
        f"radii at levels {top - 1}..1 [mm], v_z0 [mm/s], F [s^2], dQ/Q_exit Eq. (8.16)):",
        "",
    ]
    header = ["r0", "thesis v_z0", "thesis radii", "thesis F"]
    for name in res:
        header += [f"{name}: v_z0", "radii", "F", "dQ/Q"]
    rep.table(header, rows)
    summary = _fcb_summary(res)
    numbers[f"fcb_{T}s"] = summary
    i_choice = int(np.argmin(np.abs(np.asarray(trials) - thesis_choice[T])))
    numbers[f"thesis_{T}s"] = {
        "r0_m": np.asarray(trials, float),
        "v_z0": tt["optimum"][:, 0],
        "F": tt["optimum_F"],
        "chosen_r0_m": thesis_choice[T],
        "chosen_r_m": tt["optimum"][i_choice, 1 : len(zn)],
    }
    rep.md += [
        f"Chosen start (smallest |dQ|): thesis {thesis_choice[T] * 1000:.0f} mm; "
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
    _fcb_figures(rep, T, res, trials, tt, zn, thesis_choice[T])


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


def _fcb_figures(rep: Report, T, res: dict, trials, tt: dict, zn, choice_m: float) -> None:
    """dQ/Q_exit against the trial start (Fig. 8.3 / 8.7) and the FCB against the thesis's
    (Figs 8.5-8.6 / 8.9-8.10)."""
    with rep.figure(
        f"inverse_scan_{T}s.png",
        f"dQ/Q_exit against the trial start at {T} s (cf. Fig. {'8.3' if T == 10 else '8.7'})",
        size=(6, 4),
    ) as (fig, ax):
        for name, r in res.items():
            ax.plot([1000 * x[0] for x in r.trials], [x[2] for x in r.trials], "o-", label=name)
        ax.axhline(0, color="k", lw=0.8)
        ax.axvline(1000 * choice_m, color="C3", ls=":", label="thesis's choice")
        ax.set_xlabel("trial r0 [mm]")
        ax.set_ylabel("dQ / Q_exit")
        ax.legend(fontsize=8)
    with rep.figure(
        f"inverse_fcb_{T}s.png",
        f"FCB at {T} s: initial Eq. (8.9), ours and the "
        f"thesis's (cf. Figs {'8.5-8.6' if T == 10 else '8.9-8.10'})",
        size=(5.5, 6),
    ) as (fig, ax):
        k = int(np.argmin(abs(trials - choice_m)))
        zz = np.concatenate([zn, [0.0]])
        ax.plot(
            1000 * np.concatenate([[trials[k]], tt["initial"][k, 1:], [0.0]]),
            zz,
            "k:",
            label="initial Eq. (8.9)",
        )
        ax.plot(
            1000 * np.concatenate([[trials[k]], tt["optimum"][k, 1:], [0.0]]),
            zz,
            "ks-",
            label=f"thesis (r0 = {choice_m * 1000:.0f} mm)",
        )
        for name, r in res.items():
            p = r.constrained or r.chosen[1]
            rr = p.r_m if len(p.r_m) == len(zz) else np.concatenate([p.r_m, [0.0]])
            ax.plot(1000 * rr, zz, "o-", label=f"ours, {name}")
        ax.set_xlabel("r [mm]")
        ax.set_ylabel("z [m]")
        ax.set_xlim(0, 325)
        ax.legend(fontsize=8)


def _level6(rep: Report, g, fields: dict, ms: dict, numbers: dict, B_kinematic_m) -> None:
    """The level-6 velocity profile at 20 s, its influx and the fully developed check
    Eqs. (7.18)-(7.20) and Eqs. (8.24)-(8.27), with the figures."""
    # the level-6 velocity profile at 20 s and the influx check
    r0 = np.arange(10, 151, 10) / 1000
    profiles = {}
    for mode, f in fields.items():
        try:
            v, fits = velocity_profile(g, f, np.arange(6, 0, -1) / 10, r0, T_S_8_23)
            profiles[mode] = (v, fits)
        except InverseError as exc:
            rep.md.append(f"velocity profile ({mode} field): {exc}")
    q_exit = ms["discharge_rate_concentric_m3_s"]
    # Eqs. (7.18)-(7.20): the influx through level 6 inside the 10 s and the 20 s FCB (10 s: the
    # profile up to that FCB's level-6 radius), the first within eps_q is the fully developed
    r6 = {}
    for T in VOLUMES:
        pick = numbers.get(f"fcb_{T}s", {}).get("to the outlet", {})
        rr = pick.get("chosen_r_m")
        if rr is not None:
            top = 7 if T == 10 else 6
            r6[T] = float(rr[top - 6])  # the node at level 6
    for mode, (v, _) in profiles.items():
        flux = {
            T: influx(g, r0[r0 <= r + 1e-9], v[r0 <= r + 1e-9])
            for T, r in r6.items()
            if (r0 <= r + 1e-9).any()
        }
        numbers[f"fully_developed_{mode}"] = fully_developed_fcb(flux, ms["dilation"], q_exit)
    rows = [["thesis Eqs. (8.24)-(8.27)", "21.4 ... 7.7", "5.83e5", "4.80e5", "3.4 %"]]
    for mode, (v, _) in profiles.items():
        chk = fully_developed_check(influx(g, r0, v), ms["dilation"], q_exit)
        numbers[f"influx_{mode}"] = dataclasses.asdict(chk) | {"v_m_s": v}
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
        "q_exit = 4.97e5 mm^3/s Eq. (8.27):",
        "",
    ]
    rep.table(
        ["", "v_z0 from the axis out", "q", "q_1 = (1 - psi) q", "|q_1 - q_exit| / q_exit"], rows
    )
    for mode in profiles:
        fd = numbers.get(f"fully_developed_{mode}")
        if fd:
            rep.md.append(
                f"Influx criterion Eq. (7.20), eps_q = {fd.eps_q:.0%}, {mode} field: "
                + ", ".join(
                    f"{t} s inside r = {1000 * r6[t]:.0f} mm: {100 * c.relative_difference:.1f} %"
                    for t, c in fd.checks.items()
                )
                + (
                    f"; fully developed at {fd.time_s} s (thesis: 20 s)."
                    if fd.time_s
                    else "; no time qualifies (thesis: 20 s)."
                )
            )
    rep.md.append("")
    _level6_figures(rep, g, fields, profiles, r0, q_exit, B_kinematic_m)


def _level6_figures(rep: Report, g, fields, profiles, r0, q_exit, B_kinematic_m) -> None:
    """The level-6 velocity against the thesis's Eq. (8.24) and the kinematic field (Figs
    8.14a, 8.15), and the inferred paths from level 6 (Fig. 8.13a)."""
    with rep.figure(
        "inverse_velocity_level6.png",
        "Vertical velocity at level 6, 20 s (cf. Fig. "
        "8.14a), with the kinematic field for comparison (cf. Fig. 8.15)",
        size=(6, 4),
    ) as (fig, ax):
        ax.plot(1000 * r0, V_8_24, "ks-", label="thesis Eq. (8.24)")
        for mode, (v, _) in profiles.items():
            ax.plot(1000 * r0, 1000 * v, "o-", label=f"ours, {mode} field")
        if B_kinematic_m:
            rr = np.linspace(0.005, 0.2, 60)
            ax.plot(
                1000 * rr,
                1000 * velocity(g, rr, np.full_like(rr, 0.6), q_exit, B_kinematic_m)[1],
                "--",
                label=f"kinematic, B = {B_kinematic_m * 1000:.2f} mm",
            )
        ax.set_xlabel("r [mm]")
        ax.set_ylabel("downward speed [mm/s]")
        ax.legend(fontsize=8)
    if "bilinear" in profiles:
        with rep.figure(
            "inverse_paths_level6.png",
            "Inferred paths from level 6 (r0 = 50, 100, 150 mm; cf. Fig. 8.13a)",
            size=(5, 6),
        ) as (fig, ax):
            for i in (4, 9, 14):
                p = profiles["bilinear"][1][i]
                ax.plot(1000 * p.r_m, p.z_m, "o-", label=f"r0 = {1000 * r0[i]:.0f} mm")
            ax.set_xlabel("r [mm]")
            ax.set_ylabel("z [m]")
            ax.legend(fontsize=8)


def _axis_speeds(rep: Report, g, fields: dict, numbers: dict) -> None:
    """Speeds 10 mm from the axis at levels 6, 4 and 3 (Figs 8.14b-c)."""
    # levels 4 and 3 (Figs 8.14b-c): axis speeds (thesis: 26.3 and 35.1 mm/s, 21.2 at level 6)
    axis = {}
    for lv in (6, 4, 3):
        try:
            v, _ = velocity_profile(g, fields["bilinear"], np.arange(lv, 0, -1) / 10, [0.01])
            axis[lv] = float(v[0])
        except InverseError:
            axis[lv] = math.nan
    numbers["axis_speed_m_s"] = axis
    rep.md += [
        "Speed 10 mm from the axis: "
        + ", ".join(f"level {lv}: {fmt(v, '.1f', 1000)} mm/s" for lv, v in axis.items())
        + " (thesis 8.7.1: 21.2, 26.3, 35.1 mm/s at levels 6, 4, 3).",
        "",
    ]


def _fields_figure(rep: Report, fields: dict, t81: dict) -> None:
    """The bilinear and jump-preserving interpolations between markers (Fig. 8.12)."""
    # Fig. 8.12: the two interpolations at the levels where the FCB crosses between markers
    with rep.figure(
        "inverse_fields.png",
        "Residence time between markers: bilinear against "
        "jump-preserving interpolation (cf. Fig. 8.12)",
        size=(7, 4),
    ) as (fig, ax):
        s = np.linspace(0, 0.3, 301)
        for k, col in ((0, "C0"), (2, "C1"), (4, "C2")):
            ax.plot(
                1000 * s,
                fields["bilinear"].level_profile(k, s),
                col + "-",
                label=f"z = {t81['z_m'][k]:.1f} m, bilinear",
            )
            ax.plot(
                1000 * s, fields["jump"].level_profile(k, s), col + "--", label="jump-preserving"
            )
            ax.plot(1000 * t81["r_m"], fields["bilinear"].T_s[k], col + "o")
        ax.set_xlabel("r [mm]")
        ax.set_ylabel("residence time [s]")
        ax.legend(fontsize=7)


def _stream_tubes(rep: Report, g, fields: dict, ms: dict, numbers: dict) -> None:
    """The stream-tube fan on Table 8.1 against Table 3.6 (and Fig. 8.15's kinematic B)."""
    q_exit = ms["discharge_rate_concentric_m3_s"]
    # stream tubes on the same data (steady core, no stationary times)
    q_flow = q_exit / (1 - ms["dilation"])
    t36 = load_table_3_6()
    try:
        st = fit_stream_tubes(g, fields["jump"], q_flow, n_tubes=5)
        numbers["stream_tubes"] = {
            "z_m": st.z_m,
            "fcb_m": st.fcb_m["radial"],
            "speed_m_s": st.speed_m_s,
            "mid_m": st.mid_m,
        }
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
    except StreamTubeError as exc:
        rep.md.append(f"Stream tubes on Table 8.1: {exc}")


def _why_ours_differ(rep: Report, numbers: dict, q_exit: float) -> None:
    """The section's closing reasons, every number read from ``numbers`` (issue 13 item 4)."""
    rep.md += [
        "**Why ours differ from the thesis's.**",
        "- " + _fits_line(numbers),
        "- " + _fcb_line(numbers),
        "- The level-6 profile and its influx depend on the interpolation across the "
        "FCB and on which minimum each path fit finds (`fit_path` multi-starts, issue 14): "
        f"q_1 is {_versus(numbers['influx_bilinear'], q_exit)} q_exit with the bilinear "
        f"field, {_versus(numbers['influx_jump'], q_exit)} with the jump-preserving one "
        "(thesis 3.4 % above, Eq. (8.27)).",
        "- " + _fan_line(numbers),
        "",
    ]


def _fits_line(numbers: dict) -> str:
    """How exact the path fits are, and their start speeds against the thesis's."""
    ours = [numbers[f"fcb_{T}s"][n] for T in (10, 20) for n in numbers[f"fcb_{T}s"]]
    F = np.concatenate([o["trial_F"] for o in ours])
    thesis_F = np.concatenate([numbers[f"thesis_{T}s"]["F"] for T in (10, 20)])
    speeds = "; ".join(
        f"{VARIANT_NAMES.get(n, n)}: {_signed_range(ratios)}"
        for n, ratios in _start_speed_ratios(numbers).items()
    )
    return (
        f"The fits are exact or nearly (F at most {fmt(np.nanmax(F), '.2g')} s^2 against the "
        f"thesis's {fmt(np.min(thesis_F), '.1f')}-{fmt(np.max(thesis_F), '.0f')} s^2): with as "
        "many residuals as unknowns (or one fewer, in the thesis's own form), the times do "
        "not single out one path, and the solution depends on the start and the optimiser. "
        "Our start speeds against the thesis's at the same trial radius, both times: "
        f"{speeds}."
    )


#: How the closing reasons name the path variants.
VARIANT_NAMES = {"thesis": "the thesis's form"}


def _start_speed_ratios(numbers: dict) -> dict:
    """variant -> our start speed over the thesis's, every trial of both times."""
    names = numbers["fcb_10s"].keys()
    return {
        n: np.concatenate(
            [
                numbers[f"fcb_{T}s"][n]["trial_v_z0"] / numbers[f"thesis_{T}s"]["v_z0"]
                for T in (10, 20)
                if n in numbers[f"fcb_{T}s"]
            ]
        )
        for n in names
    }


def _signed_range(ratio) -> str:
    """``"14-40 % below"`` (or above, or ``"-20 to +87 %"`` where the signs differ)."""
    d = 100 * (np.asarray(ratio, float) - 1)
    lo, hi = round(float(np.nanmin(d))), round(float(np.nanmax(d)))
    if hi < 0:
        return f"{_range(d)} % below"
    if lo > 0:
        return f"{_range(d)} % above"
    return f"{lo:+d} to {hi:+d} %"


def _fcb_line(numbers: dict) -> str:
    """The chosen starts and radii at 20 s and 10 s against the thesis's choices."""
    ours20, th20 = numbers["fcb_20s"]["to the outlet"], numbers["thesis_20s"]
    ours10, th10 = numbers["fcb_10s"]["to the outlet"], numbers["thesis_10s"]
    radii = ", ".join(
        fmt(r, ".0f", 1000) for r in ours20["chosen_r_m"][1 : len(th20["chosen_r_m"]) + 1]
    )
    k = int(np.argmin(np.abs(ours10["trial_r0_m"] - th10["chosen_r0_m"])))
    return (
        f"At 20 s the volume balance picks the start {fmt(ours20['chosen_r0_m'], '.0f', 1000)} "
        f"mm (thesis {fmt(th20['chosen_r0_m'], '.0f', 1000)} mm), radii {radii} mm against "
        f"{', '.join(fmt(r, '.1f', 1000) for r in th20['chosen_r_m'])} mm. At 10 s it picks "
        f"{fmt(ours10['chosen_r0_m'], '.0f', 1000)} mm where the thesis picks "
        f"{fmt(th10['chosen_r0_m'], '.0f', 1000)} mm: our Q_flow above the top node (a straight "
        "line to the crater's rim) is smaller than the thesis's unprinted one, so at the "
        f"thesis's start our dQ/Q_exit is {fmt(ours10['trial_dq'][k], '+.3f')}, not 0."
    )


def _fan_line(numbers: dict) -> str:
    """The stream-tube fan's edge against Table 3.6 where the steady fan applies."""
    st = numbers.get("stream_tubes")
    if not st:
        return "The stream-tube fan did not fit Table 8.1 (above)."
    t36 = load_table_3_6()
    z = np.asarray(st["z_m"], float)
    mid = (z > 0.15) & (z <= 0.5 + 1e-9)
    inside = 1000 * (np.interp(z[mid], t36["z_m"], t36["concentric_m"]) - st["fcb_m"][mid])
    return (
        "The stream-tube fan is steady: it reads the waiting of the feeding zone as slow "
        "flow, so its edge is not the FCB near the top or at level 1; at "
        f"{z[mid][0]:.1f}-{z[mid][-1]:.1f} m it lies {_range(inside)} mm "
        f"{'inside' if np.median(inside) > 0 else 'outside'} Table 3.6."
    )


def _range(v) -> str:
    """``"26-38"``: the rounded extremes of magnitudes (one number if they agree)."""
    lo, hi = (round(float(x)) for x in (np.nanmin(np.abs(v)), np.nanmax(np.abs(v))))
    return f"{lo}" if lo == hi else f"{lo}-{hi}"


def _versus(check: dict, q_exit: float) -> str:
    """``"8.0 % above"``: an influx check's q_1 against q_exit, read from the result."""
    d = (check["q1_m3_s"] - q_exit) / q_exit
    return f"{100 * abs(d):.1f} % {'above' if d > 0 else 'below'}"
