"""Figures of the inverse-analysis report section (:mod:`analysis.report.inverse`): the
trial scans and FCBs at 10 s and 20 s in the manner of Figs 8.3-8.10, the residence-time
field between markers (Fig. 8.12), and the level-6 velocity and paths (Figs 8.13a-8.15)."""

from __future__ import annotations

import numpy as np

from analysis.models.kinematic import velocity
from analysis.report.tools import Report

#: Eq. (8.24): the thesis's level-6 velocity profile [mm/s]
V_8_24 = [21.4, 21.4, 21.3, 21.3, 20.8, 20.1, 20.1, 19.6, 19.2, 18.8, 17.5, 15.8, 12.0, 9.4, 7.7]


def fcb_figures(rep: Report, T, res: dict, trials, tt: dict, zn, choice_m: float) -> None:
    """dQ/Q_exit against the trial start (Fig. 8.3 / 8.7) and the FCB against the thesis's
    (Figs 8.5-8.6 / 8.9-8.10).

    Parameters
    ----------
    rep : the report the figures go into
    T : the time [s] (10 or 20)
    res : field name -> its :class:`~analysis.inverse.single_path.FCBAtTime`
    trials : the trial starts r0 [m]
    tt : the thesis's paths, ``initial`` and ``optimum`` radii per trial [m]
    zn : the levels, descending [m]
    choice_m : the thesis's chosen start [m]
    """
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


def fields_figure(rep: Report, fields: dict, t81: dict) -> None:
    """The bilinear and jump-preserving interpolations between markers (Fig. 8.12).

    Parameters
    ----------
    rep : the report the figure goes into
    fields : ``bilinear`` and ``jump`` residence-time fields
    t81 : Table 8.1 (``z_m``, ``r_m``)
    """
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


def level6_figures(rep: Report, g, profiles, r0, q_exit, B_kinematic_m) -> None:
    """The level-6 velocity against the thesis's Eq. (8.24) and the kinematic field (Figs
    8.14a, 8.15), and the inferred paths from level 6 (Fig. 8.13a).

    Parameters
    ----------
    rep : the report the figures go into
    g : the half-cylinder geometry
    profiles : field name -> (speeds [m/s], paths) of the level-6 profile
    r0 : the profile's starts [m]
    q_exit : the discharge rate [m^3/s]
    B_kinematic_m : the kinematic field's B [m] (None: no kinematic curve)
    """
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
