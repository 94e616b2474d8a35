"""Report sections for the kinematic and engineering models on one dataset (Zhang 1997, ch. 6):
fits beside the thesis's parameters, and figures in the manner of Figs 6.3-6.4 (predicted
against measured residence times), 6.6-6.8 (velocities), 6.9-6.12 (FCBs and their
sensitivity to B and h_t). Any geometry: the same code serves the thesis silos and the
planar synthetic experiments."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from analysis.core.tracer_groups import distances, level_heights
from analysis.models.engineering_model import predict
from analysis.models.kinematic import velocity
from analysis.models.kinematic_fcb import (
    fcb_centre_line_fraction,
    fcb_flux_streamline,
    fcb_trajectory_type,
)
from analysis.models.kinematic_fit import (
    FitError,
    centre_line_B,
    fit_engineering_model,
    model_inputs,
)
from analysis.report.tools import Report, finish_level_grid, fmt, level_grid
from silo_io.residence_table import ResidenceTable


@dataclass(frozen=True)
class KinematicSection:
    """The engineering model on one data set, computed once; :func:`render_kinematic` writes
    the section from it alone.

    Attributes
    ----------
    centre_line : :func:`~analysis.models.kinematic_fit.centre_line_B`'s parameters (B [m],
        its 95 % interval, RMS [s], B per level)
    fits : estimate name -> :func:`~analysis.models.kinematic_fit.fit_engineering_model`'s
        parameters (B and h_t fitted; B fitted at the thesis's h_t)
    fit_failures : one line per fit that failed
    B_m, top_layer_m : the parameters the figures draw [m]: the fit of both if it succeeded
    thesis : the thesis's ``{"B_m", "top_layer_m"}`` [m], or None
    thesis_params_rms_s : the RMS residual [s] of the thesis's parameters (NaN without them)
    recorded : how many tracers have a recorded time
    z_m : (n_levels,) level heights [m]
    curve_s_m : (n,) offsets [m] the predicted curves are drawn at
    curves : ``"ours"`` / ``"thesis"`` -> (B [m], h_t [m], (n_levels, n) residence times [s])
    speed_s_m, speed_w_m_s : offsets [m] and (n_levels, n) downward speeds [m/s] at the levels
    axis_z_m, axis_w_m_s, axis_semi : heights [m], the axis speed [m/s] and the
        semi-infinite solution's normalised speed (Eq. (6.7)) down the axis
    q_mean_m3_s, area_m2, half_width_m : mean rate, plan area, axis-to-wall distance
    R_over_B : ``half_width_m / B_m``
    fcb : ``{"z_m", "trajectory_type_m", "flux_99_m", "centre_1pct_m"}``: the model's FCB by
        its three definitions (the last three: branch -> offsets [m])
    trajectories : ((level, paths), ...): predicted paths (each (k, 2) offset, z [m])
    sensitivity : ``"par=value"`` -> the trajectory-type FCB (branch -> offsets [m]) at
        ``fcb["z_m"]``, in the order drawn (empty without a sensitivity request)
    """

    centre_line: dict
    fits: dict
    fit_failures: list
    B_m: float
    top_layer_m: float
    thesis: dict | None
    thesis_params_rms_s: float
    recorded: int
    z_m: np.ndarray
    curve_s_m: np.ndarray
    curves: dict
    speed_s_m: np.ndarray
    speed_w_m_s: np.ndarray
    axis_z_m: np.ndarray
    axis_w_m_s: np.ndarray
    axis_semi: np.ndarray
    q_mean_m3_s: float
    area_m2: float
    half_width_m: float
    R_over_B: float
    fcb: dict
    trajectories: tuple
    sensitivity: dict

    def to_dict(self) -> dict[str, Any]:
        """``report.json``'s entry (its keys as before the section was split).

        Returns
        -------
        dict
        """
        out = {
            "centre_line": self.centre_line,
            "fits": self.fits,
            "R_over_B": self.R_over_B,
            "fcb": self.fcb,
        }
        if self.thesis is not None:
            out["thesis_params_rms_s"] = self.thesis_params_rms_s
        if self.sensitivity:
            out["fcb_sensitivity"] = self.sensitivity
        return out


def _rms(pred: np.ndarray, meas: np.ndarray, t_end: float) -> float:
    ok = np.isfinite(meas)
    p = np.where(np.isfinite(pred), pred, t_end)
    return float(np.sqrt(np.mean((p[ok] - meas[ok]) ** 2)))


def compute_kinematic(
    table: ResidenceTable,
    geometry,
    *,
    thesis: dict | None = None,
    rate=None,
    sensitivity=None,
) -> KinematicSection:
    """Fit the engineering model on ``table`` and compute every curve the section draws.

    Parameters
    ----------
    table : residence times with an ``experiment`` header
    geometry : any :class:`~analysis.core.geometry.Geometry`
    thesis : the thesis's ``{"B_m", "top_layer_m"}`` [m] to compare with
    rate : a varying discharge rate (callable of t [s], m^3/s)
    sensitivity : ``{"B_m": [..], "top_layer_m": [..]}`` [m] for the FCB's sensitivity

    Returns
    -------
    KinematicSection
    """
    inputs = model_inputs(table, rate)
    t_end = inputs.discharge.t_end_s
    cl, _ = centre_line_B(table, geometry, inputs)
    fits, failures = _fits(table, geometry, rate, thesis)
    best = fits.get("B and h_t fitted") or next(iter(fits.values()))
    B, h = best["B_m"], best["top_layer_m"]
    levels, z = level_heights(table)
    wall = geometry.outer_wall_m
    data = table.select(np.isfinite(table.residence_s))
    thesis_rms = math.nan
    if thesis is not None:
        pt = predict(
            geometry,
            data.offset_m,
            data.z_m,
            B_m=thesis["B_m"],
            top_layer_m=thesis["top_layer_m"],
            **vars(inputs),
        )
        thesis_rms = _rms(pt.residence_s, data.residence_s, t_end)
    sets = {"ours": (B, h)} | ({"thesis": (thesis["B_m"], thesis["top_layer_m"])} if thesis else {})
    s_curve, curves = _curves(geometry, z, sets, inputs)
    q_mean = inputs.discharge.volume_end / t_end
    fcb = _model_fcb(geometry, z, B, h, q_mean, inputs)
    return KinematicSection(
        centre_line=cl,
        fits=fits,
        fit_failures=failures,
        B_m=B,
        top_layer_m=h,
        thesis=thesis,
        thesis_params_rms_s=thesis_rms,
        recorded=len(data),
        z_m=z,
        curve_s_m=s_curve,
        curves=curves,
        **_speeds(geometry, z, B, q_mean, inputs.fill_height_m),
        q_mean_m3_s=q_mean,
        area_m2=geometry.plan_area_m2(),
        half_width_m=wall,
        R_over_B=wall / B,
        fcb=fcb,
        trajectories=_trajectories(geometry, levels, z, B, h, inputs),
        sensitivity=_sensitivity(geometry, fcb["z_m"], B, h, thesis, inputs, sensitivity),
    )


def _curves(geometry, z, sets: dict, inputs) -> tuple[np.ndarray, dict]:
    """Figs 6.3-6.4's predicted curves: 40 offsets [m] to the wall, and per parameter set
    (name -> (B, h_t)) the residence times (n_levels, 40) [s]."""
    s_curve = np.linspace(0, geometry.outer_wall_m * 0.999, 40)
    S, Z = np.meshgrid(s_curve, z)
    curves = {
        name: (
            b,
            hh,
            predict(
                geometry, S.ravel(), Z.ravel(), B_m=b, top_layer_m=hh, **vars(inputs)
            ).residence_s.reshape(S.shape),
        )
        for name, (b, hh) in sets.items()
    }
    return s_curve, curves


def _speeds(geometry, z, B: float, q_mean: float, fill_height_m: float) -> dict:
    """Figs 6.6-6.8: the speed profiles at the levels and down the axis, with the
    semi-infinite solution (normalised as Eq. (6.5)); :class:`KinematicSection`'s fields."""
    wall = geometry.outer_wall_m
    s = np.linspace(0, wall, 200)
    w = np.array([velocity(geometry, s, np.full_like(s, zz), q_mean, B)[1] for zz in z])
    zc = np.linspace(0.02, fill_height_m, 200)
    _, wc = velocity(geometry, np.zeros_like(zc), zc, q_mean, B)
    if geometry.coordinates == "cartesian":
        semi = geometry.plan_area_m2() / np.sqrt(4 * math.pi * B * zc)
    else:
        semi = (wall / (4 * B)) * wall / zc  # Eq. (6.7)
    return {
        "speed_s_m": s,
        "speed_w_m_s": w,
        "axis_z_m": zc,
        "axis_w_m_s": wc,
        "axis_semi": semi,
    }


def _model_fcb(geometry, z, B: float, h: float, q_mean: float, inputs) -> dict:
    """Fig 6.9: the fitted model's FCB by its three definitions at 14 heights."""
    zf = np.linspace(max(0.02, 0.05 * z.min()), inputs.fill_height_m * 0.98, 14)
    return {
        "z_m": zf,
        "trajectory_type_m": fcb_trajectory_type(
            geometry, zf, B_m=B, top_layer_m=h, **vars(inputs)
        ),
        "flux_99_m": fcb_flux_streamline(geometry, zf, q_mean, B),
        "centre_1pct_m": fcb_centre_line_fraction(geometry, zf, q_mean, B),
    }


def _trajectories(geometry, levels, z, B, h, inputs) -> tuple:
    """Fig 6.10: predicted paths from two levels, a third of the way up and second from top."""
    pick = [levels[len(levels) // 3], levels[-2] if len(levels) > 2 else levels[-1]]
    out = []
    for lv in pick:
        zz = float(z[list(levels).index(lv)])
        if geometry.coordinates == "cartesian":
            s0 = np.linspace(*geometry.wall_offsets_m, 9)[1:-1]
        else:
            s0 = np.linspace(0, geometry.outer_wall_m, 7)[:-1]
        p = predict(
            geometry, s0, np.full_like(s0, zz), B_m=B, top_layer_m=h, paths=True, **vars(inputs)
        )
        out.append((lv, p.paths))
    return tuple(out)


def _sensitivity(geometry, zf, B, h, thesis, inputs, sensitivity) -> dict:
    """Figs 6.11-6.12: the trajectory-type FCB at each requested B and h_t, the others at the
    thesis's values (ours without them)."""
    out = {}
    for par in ("B_m", "top_layer_m") if sensitivity else ():
        for val in sensitivity[par]:
            base = (
                {"B_m": thesis["B_m"], "top_layer_m": thesis["top_layer_m"]}
                if thesis
                else {"B_m": B, "top_layer_m": h}
            )
            out[f"{par}={val}"] = fcb_trajectory_type(
                geometry, zf, **(base | {par: val}), **vars(inputs)
            )
    return out


def _fits(table, geometry, rate, thesis) -> tuple[dict, list]:
    """B and h_t fitted; with the thesis's h_t, B fitted alone: (fits, failure lines)."""
    fits, failures = {}, []
    try:
        fits["B and h_t fitted"] = fit_engineering_model(table, geometry, rate=rate)[0]
    except FitError as exc:
        failures.append(f"Fit of B and h_t failed: {exc}")
    if thesis is not None:
        fits["B fitted, h_t as thesis"] = fit_engineering_model(
            table, geometry, rate=rate, fit_top_layer=False, top_layer0_m=thesis["top_layer_m"]
        )[0]
    return fits, failures


def kinematic_section(
    rep: Report,
    key: str,
    label: str,
    table: ResidenceTable,
    geometry,
    *,
    thesis: dict | None = None,
    rate=None,
    time_scale: float = 1.0,
    time_unit: str = "s",
    length_unit: tuple[float, str] = (1000.0, "mm"),
    figs: dict | None = None,
    measured_fcb=None,
    sensitivity=None,
) -> KinematicSection:
    """Compute (:func:`compute_kinematic`) and write (:func:`render_kinematic`) the engineering
    model's section on ``table``; the result is also kept (as its ``to_dict``) in
    ``rep.numbers["kinematic"][key]``.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    key : the section's key in ``report.json`` and its figures' file names
    label : the data set's name in the text
    table, geometry, thesis, rate, sensitivity : as :func:`compute_kinematic`
    time_scale, time_unit, length_unit, figs, measured_fcb : as :func:`render_kinematic`

    Returns
    -------
    KinematicSection
    """
    result = compute_kinematic(table, geometry, thesis=thesis, rate=rate, sensitivity=sensitivity)
    render_kinematic(
        rep,
        key,
        label,
        table,
        result,
        time_scale=time_scale,
        time_unit=time_unit,
        length_unit=length_unit,
        figs=figs,
        measured_fcb=measured_fcb,
    )
    rep.numbers.setdefault("kinematic", {})[key] = result.to_dict()
    return result


@dataclass(frozen=True)
class _View:
    """What every figure of one kinematic section shares: the report, the result, the data
    and the display units."""

    rep: Report
    tag: str
    label: str
    figs: dict
    L: float
    Lu: str
    table: ResidenceTable
    time_scale: float
    time_unit: str
    k: KinematicSection


def render_kinematic(
    rep: Report,
    key: str,
    label: str,
    table: ResidenceTable,
    result: KinematicSection,
    *,
    time_scale: float = 1.0,
    time_unit: str = "s",
    length_unit: tuple[float, str] = (1000.0, "mm"),
    figs: dict | None = None,
    measured_fcb=None,
) -> None:
    """The fits table and Figs 6.3-6.12's kinds from ``result`` alone.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    key : the section's key (figure file names)
    label : the data set's name in the text
    table : the measured times the figures draw
    result : the section's result
    time_scale, time_unit : times shown divided by ``time_scale`` [s], in ``time_unit``
    length_unit : (factor [1/m], name) lengths are shown in
    figs : figure kind -> the thesis figure it imitates
    measured_fcb : (z [m], offset [m]) of a measured FCB to draw beside the model's
    """
    L, Lu = length_unit
    v = _View(rep, key.lower(), label, figs or {}, L, Lu, table, time_scale, time_unit, result)
    rep.md += result.fit_failures
    _fits_table(v)
    _figure_model_vs_measured(v)
    _figure_velocity(v)
    _figure_model_fcb(v, measured_fcb)
    _figure_trajectories(v)
    _figure_sensitivity(v)


def _fits_table(v: _View) -> None:
    """The fitted estimates (B, h_t, RMS) beside the thesis's, and the centre-line B per level."""
    k, L, Lu, ts = v.k, v.L, v.Lu, v.time_scale
    cl = k.centre_line
    rows = [
        [
            "centre line (semi-infinite), pooled",
            fmt(cl["B_m"], ".2f", L) + " ± " + fmt(cl["B_m_ci95"], ".2f", L),
            "-",
            fmt(cl["rms_s"] / ts, ".3g") + " (axis tracers)",
        ]
    ]
    for name, p in k.fits.items():
        ci_h = (
            ""
            if not math.isfinite(p.get("top_layer_m_ci95", math.nan))
            else " ± " + fmt(p["top_layer_m_ci95"], ".2f")
        )
        h = (
            fmt(p["top_layer_m"], ".3f")
            + ci_h
            + (" (at bound)" if "top_layer_m" in p["at_bound"] else "")
        )
        rows.append(
            [
                name,
                fmt(p["B_m"], ".2f", L) + " ± " + fmt(p["B_m_ci95"], ".2f", L),
                h,
                fmt(p["rms_s"] / ts, ".3g"),
            ]
        )
    if k.thesis is not None:
        rows.append(
            [
                "thesis's parameters",
                fmt(k.thesis["B_m"], ".2f", L),
                fmt(k.thesis["top_layer_m"], ".3f"),
                fmt(k.thesis_params_rms_s / ts, ".3g"),
            ]
        )
    v.rep.md += [
        f"B [{Lu}] (95 % interval), h_t [m], RMS residual of the residence times "
        f"[{v.time_unit}] over {k.recorded} recorded tracers:",
        "",
    ]
    v.rep.table(["estimate", f"B [{Lu}]", "h_t [m]", f"RMS [{v.time_unit}]"], rows)
    bz = cl["B_per_level"]
    v.rep.md += [
        "B(z) by the centre-line method, level by level: "
        + ", ".join(f"{fmt(z, '.2f')} m: {fmt(b, '.1f', L)}" for z, b in zip(bz["z_m"], bz["B_m"]))
        + f" {Lu}.",
        "",
    ]


def _figure_model_vs_measured(v: _View) -> None:
    """Figs 6.3-6.4: predicted against measured residence times, level by level."""
    k, table, L, Lu, ts = v.k, v.table, v.L, v.Lu, v.time_scale
    levels, _ = level_heights(table)
    dist = distances(table)
    ncols, nrows = level_grid(len(levels))
    with v.rep.figure(
        f"{v.tag}_model_vs_measured.png",
        f"{v.label}: predicted and measured residence "
        f"times (cf. Figs {v.figs.get('times', '6.3-6.4')})",
        size=(3.3 * ncols, 2.7 * nrows),
        ncols=ncols,
        nrows=nrows,
        sharex=True,
    ) as (fig, axes):
        for i, lv in enumerate(levels):
            ax = axes.flat[i]
            m = (table.level == lv) & np.isfinite(table.residence_s)
            ax.plot(L * dist[m], table.residence_s[m] / ts, "k.", ms=4, label="measured")
            for (name, (b, hh, c)), st in zip(k.curves.items(), ("C0-", "C3--")):
                ax.plot(
                    L * k.curve_s_m,
                    c[i] / ts,
                    st,
                    label=f"{name}: B = {b * L:.3g} {Lu}, h_t = {hh:.2f} m",
                )
            ax.set_title(f"level {lv} (z = {k.z_m[i]:.2f} m)", fontsize=8)
        finish_level_grid(
            fig,
            axes,
            len(levels),
            f"distance from the outlet axis [{Lu}]",
            f"residence time [{v.time_unit}]",
            legend_size=6,
        )


def _figure_velocity(v: _View) -> None:
    """Figs 6.6-6.8: normalised velocity profiles at the levels and down the axis, Eq. (6.5)."""
    k, L, Lu = v.k, v.L, v.Lu
    norm, half = k.area_m2 / k.q_mean_m3_s, k.half_width_m
    with v.rep.figure(
        f"{v.tag}_velocity.png",
        f"{v.label}: normalised downward speed w A / q at the "
        f"seeded levels, and down the outlet axis against z / R (cf. Figs "
        f"{v.figs.get('velocity', '6.6-6.8')}), B = {k.B_m * L:.3g} {Lu}",
        size=(11, 4.2),
        ncols=2,
    ) as (fig, axes):
        for zz, w in zip(k.z_m, k.speed_w_m_s):
            axes.flat[0].plot(L * k.speed_s_m, w * norm, label=f"z = {zz:.2f} m")
        axes.flat[0].set_xlabel(f"distance from the outlet axis [{Lu}]")
        axes.flat[0].set_ylabel("w A / q")
        axes.flat[0].set_yscale("log")
        axes.flat[0].set_ylim(1e-3, None)
        axes.flat[0].legend(fontsize=7)
        axes.flat[1].plot(k.axis_z_m / half, k.axis_w_m_s * norm, label="wall-bounded series")
        axes.flat[1].plot(k.axis_z_m / half, k.axis_semi, "--", label="semi-infinite Eq. (6.7)")
        axes.flat[1].set_xlabel("z / R (planar: z / half width)")
        axes.flat[1].set_ylabel("w A / q on the axis")
        axes.flat[1].set_yscale("log")
        axes.flat[1].legend(fontsize=8)


def _figure_model_fcb(v: _View, measured_fcb) -> None:
    """Fig 6.9: the FCB by the three model definitions, with the measured one."""
    f, L, Lu = v.k.fcb, v.L, v.Lu
    with v.rep.figure(
        f"{v.tag}_model_fcb.png",
        f"{v.label}: FCB of the fitted model: trajectory type "
        f"(6.4.2), 99 % flux streamline, 1 % of the axis speed (cf. Fig. "
        f"{v.figs.get('fcb', '6.9')})",
        size=(6, 6),
    ) as (fig, ax):
        for (name, key), st in zip(
            (
                ("trajectory type", "trajectory_type_m"),
                ("99 % flux", "flux_99_m"),
                ("1 % axis speed", "centre_1pct_m"),
            ),
            ("C0-", "C1--", "C2:"),
        ):
            for j, off in enumerate(f[key].values()):
                ax.plot(L * off, f["z_m"], st, label=name if j == 0 else None)
        if measured_fcb is not None:
            ax.plot(L * measured_fcb[1], measured_fcb[0], "ks", label="measured")
        ax.set_xlabel(f"FCB offset from the outlet axis [{Lu}]")
        ax.set_ylabel("z [m]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)


def _figure_trajectories(v: _View) -> None:
    """Fig 6.10: predicted trajectories from two levels."""
    pick = [lv for lv, _ in v.k.trajectories]
    with v.rep.figure(
        f"{v.tag}_trajectories.png",
        f"{v.label}: predicted trajectories from levels "
        f"{pick[0]} and {pick[1]} (cf. Fig. {v.figs.get('paths', '6.10')})",
        size=(6, 6),
    ) as (fig, ax):
        for (_, paths), col in zip(v.k.trajectories, ("C0", "C3")):
            for path in paths:
                ax.plot(v.L * path[:, 0], path[:, 1], col + "-", lw=1)
        ax.set_xlabel(f"offset from the outlet axis [{v.Lu}]")
        ax.set_ylabel("z [m]")


def _figure_sensitivity(v: _View) -> None:
    """Figs 6.11-6.12: sensitivity of the trajectory-type FCB to B and h_t."""
    if not v.k.sensitivity:
        return
    zf = v.k.fcb["z_m"]
    with v.rep.figure(
        f"{v.tag}_fcb_sensitivity.png",
        f"{v.label}: trajectory-type FCB for two B "
        f"(left) and two h_t (right) (cf. Figs {v.figs.get('sens', '6.11-6.12')})",
        size=(11, 5),
        ncols=2,
    ) as (fig, axes):
        for ax, par in zip(axes.flat, ("B_m", "top_layer_m")):
            for name, f in v.k.sensitivity.items():
                p, val = name.split("=")
                if p != par:
                    continue
                for j, off in enumerate(f.values()):
                    ax.plot(v.L * off, zf, label=(f"{par} = {float(val):g}" if j == 0 else None))
            ax.set_xlabel(f"FCB offset [{v.Lu}]")
            ax.set_ylabel("z [m]")
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
