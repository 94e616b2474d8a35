"""Report sections for the kinematic and engineering models on one dataset (Zhang 1997, ch. 6):
fits beside the thesis's parameters, and figures in the manner of Figs 6.3-6.4 (predicted
against measured residence times), 6.6-6.8 (velocities), 6.9-6.12 (FCBs and their
sensitivity to B and h_t). Any geometry: the same code serves the thesis silos and the
planar synthetic experiments."""

from __future__ import annotations

import math
from dataclasses import dataclass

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
class _Context:
    """What every figure of one kinematic section shares: the report, the data, the fitted
    B and h_t [m], the levels and the display units."""

    rep: object
    tag: object
    label: object
    figs: object
    L: object
    Lu: object
    geometry: object
    inputs: object
    table: object
    thesis: object
    time_scale: object
    time_unit: object
    B: object
    h: object
    levels: object
    z: object
    wall: object


def _rms(pred: np.ndarray, meas: np.ndarray, t_end: float) -> float:
    ok = np.isfinite(meas)
    p = np.where(np.isfinite(pred), pred, t_end)
    return float(np.sqrt(np.mean((p[ok] - meas[ok]) ** 2)))


def _wall(geometry) -> float:
    return geometry.outer_wall_m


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
) -> dict:
    """Fit and plot the engineering model on ``table``; returns the numbers written.

    ``thesis``: the thesis's ``{"B_m", "top_layer_m"}`` to compare with; ``rate``: a varying
    discharge rate (callable); ``sensitivity``: ``{"B_m": [..], "top_layer_m": [..]}`` for the
    FCB's sensitivity figures; ``measured_fcb``: (z [m], offset [m])."""
    figs = figs or {}
    L, Lu = length_unit
    inputs = model_inputs(table, rate)
    t_end = inputs["discharge"].t_end_s
    numbers: dict = {}
    cl, _ = centre_line_B(table, geometry, inputs)
    numbers["centre_line"] = cl
    fits = numbers["fits"] = _fits(rep, table, geometry, rate, thesis)
    best = fits.get("B and h_t fitted") or next(iter(fits.values()))
    B, h = best["B_m"], best["top_layer_m"]
    levels, z = level_heights(table)
    dist = distances(table)
    tag = key.lower()
    wall = _wall(geometry)
    c = _Context(
        rep,
        tag,
        label,
        figs,
        L,
        Lu,
        geometry,
        inputs,
        table,
        thesis,
        time_scale,
        time_unit,
        B,
        h,
        levels,
        z,
        wall,
    )
    _fits_table(c, cl, fits, numbers, t_end)

    _figure_model_vs_measured(c, dist)

    # Figs 6.6-6.8: velocity profiles at the levels and down the axis (normalised as Eq. (6.5))
    q_mean = inputs["discharge"].volume_end / t_end
    area = geometry.plan_area_m2()
    norm = area / q_mean
    half = wall
    _figure_velocity(c, half, q_mean, norm, area)
    numbers["R_over_B"] = half / B

    # Fig 6.9: the FCB by the three model definitions, with the measured one
    zf = np.linspace(max(0.02, 0.05 * z.min()), inputs["fill_height_m"] * 0.98, 14)
    tt = fcb_trajectory_type(geometry, zf, B_m=B, top_layer_m=h, **inputs)
    fl = fcb_flux_streamline(geometry, zf, q_mean, B)
    cf = fcb_centre_line_fraction(geometry, zf, q_mean, B)
    numbers["fcb"] = {"z_m": zf, "trajectory_type_m": tt, "flux_99_m": fl, "centre_1pct_m": cf}
    _figure_model_fcb(c, tt, fl, cf, zf, measured_fcb)

    _figure_trajectories(c)

    _figure_sensitivity(c, sensitivity, zf, numbers)
    rep.numbers.setdefault("kinematic", {})[key] = numbers
    return numbers


def _fits(rep: Report, table, geometry, rate, thesis) -> dict:
    """B and h_t fitted; with the thesis's h_t, B fitted alone (a failed fit is reported)."""
    fits = {}
    try:
        fits["B and h_t fitted"] = fit_engineering_model(table, geometry, rate=rate)[0]
    except FitError as exc:
        rep.md.append(f"Fit of B and h_t failed: {exc}")
    if thesis is not None:
        fits["B fitted, h_t as thesis"] = fit_engineering_model(
            table, geometry, rate=rate, fit_top_layer=False, top_layer0_m=thesis["top_layer_m"]
        )[0]
    return fits


def _fits_table(c: _Context, cl, fits, numbers, t_end) -> None:
    """The fitted estimates (B, h_t, RMS) beside the thesis's, and the centre-line B per level."""
    L, time_scale, table, thesis = c.L, c.time_scale, c.table, c.thesis
    geometry, inputs, rep, Lu = c.geometry, c.inputs, c.rep, c.Lu
    time_unit = c.time_unit
    rows = [
        [
            "centre line (semi-infinite), pooled",
            fmt(cl["B_m"], ".2f", L) + " ± " + fmt(cl["B_m_ci95"], ".2f", L),
            "-",
            fmt(cl["rms_s"] / time_scale, ".3g") + " (axis tracers)",
        ]
    ]
    for name, p in fits.items():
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
                fmt(p["rms_s"] / time_scale, ".3g"),
            ]
        )
    data = table.select(np.isfinite(table.residence_s))
    if thesis is not None:
        pt = predict(
            geometry,
            data.offset_m,
            data.z_m,
            B_m=thesis["B_m"],
            top_layer_m=thesis["top_layer_m"],
            **inputs,
        )
        numbers["thesis_params_rms_s"] = _rms(pt.residence_s, data.residence_s, t_end)
        rows.append(
            [
                "thesis's parameters",
                fmt(thesis["B_m"], ".2f", L),
                fmt(thesis["top_layer_m"], ".3f"),
                fmt(numbers["thesis_params_rms_s"] / time_scale, ".3g"),
            ]
        )
    rep.md += [
        f"B [{Lu}] (95 % interval), h_t [m], RMS residual of the residence times "
        f"[{time_unit}] over {len(data)} recorded tracers:",
        "",
    ]
    rep.table(["estimate", f"B [{Lu}]", "h_t [m]", f"RMS [{time_unit}]"], rows)
    bz = cl["B_per_level"]
    rep.md += [
        "B(z) by the centre-line method, level by level: "
        + ", ".join(f"{fmt(z, '.2f')} m: {fmt(b, '.1f', L)}" for z, b in zip(bz["z_m"], bz["B_m"]))
        + f" {Lu}.",
        "",
    ]


def _figure_model_vs_measured(c: _Context, dist) -> None:
    """Figs 6.3-6.4: predicted against measured residence times, level by level."""
    levels, wall, rep, tag = c.levels, c.wall, c.rep, c.tag
    label, figs, B, h = c.label, c.figs, c.B, c.h
    thesis, z, geometry, inputs = c.thesis, c.z, c.geometry, c.inputs
    table, L, time_scale, Lu = c.table, c.L, c.time_scale, c.Lu
    time_unit = c.time_unit
    # Figs 6.3-6.4: predicted against measured, level by level
    ncols, nrows = level_grid(len(levels))
    s_curve = np.linspace(0, wall * 0.999, 40)
    with rep.figure(
        f"{tag}_model_vs_measured.png",
        f"{label}: predicted and measured residence "
        f"times (cf. Figs {figs.get('times', '6.3-6.4')})",
        size=(3.3 * ncols, 2.7 * nrows),
        ncols=ncols,
        nrows=nrows,
        sharex=True,
    ) as (fig, axes):
        sets = {"ours": (B, h)} | (
            {"thesis": (thesis["B_m"], thesis["top_layer_m"])} if thesis else {}
        )
        curves = {}
        for name, (b, hh) in sets.items():
            S, Z = np.meshgrid(s_curve, z)
            curves[name] = predict(
                geometry, S.ravel(), Z.ravel(), B_m=b, top_layer_m=hh, **inputs
            ).residence_s.reshape(S.shape)
        for i, lv in enumerate(levels):
            ax = axes.flat[i]
            m = (table.level == lv) & np.isfinite(table.residence_s)
            ax.plot(L * dist[m], table.residence_s[m] / time_scale, "k.", ms=4, label="measured")
            for (name, c), st in zip(curves.items(), ("C0-", "C3--")):
                b, hh = sets[name]
                ax.plot(
                    L * s_curve,
                    c[i] / time_scale,
                    st,
                    label=f"{name}: B = {b * L:.3g} {Lu}, h_t = {hh:.2f} m",
                )
            ax.set_title(f"level {lv} (z = {z[i]:.2f} m)", fontsize=8)
        finish_level_grid(
            fig,
            axes,
            len(levels),
            f"distance from the outlet axis [{Lu}]",
            f"residence time [{time_unit}]",
            legend_size=6,
        )


def _figure_velocity(c: _Context, half, q_mean, norm, area) -> None:
    """Figs 6.6-6.8: normalised velocity profiles at the levels and down the axis, Eq. (6.5)."""
    rep, tag, label, figs = c.rep, c.tag, c.label, c.figs
    B, L, Lu, z = c.B, c.L, c.Lu, c.z
    geometry, inputs = c.geometry, c.inputs
    with rep.figure(
        f"{tag}_velocity.png",
        f"{label}: normalised downward speed w A / q at the "
        f"seeded levels, and down the outlet axis against z / R (cf. Figs "
        f"{figs.get('velocity', '6.6-6.8')}), B = {B * L:.3g} {Lu}",
        size=(11, 4.2),
        ncols=2,
    ) as (fig, axes):
        s = np.linspace(0, half, 200)
        for zz in z:
            _, w = velocity(geometry, s, np.full_like(s, zz), q_mean, B)
            axes.flat[0].plot(L * s, w * norm, label=f"z = {zz:.2f} m")
        axes.flat[0].set_xlabel(f"distance from the outlet axis [{Lu}]")
        axes.flat[0].set_ylabel("w A / q")
        axes.flat[0].set_yscale("log")
        axes.flat[0].set_ylim(1e-3, None)
        axes.flat[0].legend(fontsize=7)
        zc = np.linspace(0.02, inputs["fill_height_m"], 200)
        _, wc = velocity(geometry, np.zeros_like(zc), zc, q_mean, B)
        axes.flat[1].plot(zc / half, wc * norm, label="wall-bounded series")
        if geometry.coordinates == "cartesian":
            semi = area / np.sqrt(4 * math.pi * B * zc)
        else:
            semi = (half / (4 * B)) * half / zc  # Eq. (6.7)
        axes.flat[1].plot(zc / half, semi, "--", label="semi-infinite Eq. (6.7)")
        axes.flat[1].set_xlabel("z / R (planar: z / half width)")
        axes.flat[1].set_ylabel("w A / q on the axis")
        axes.flat[1].set_yscale("log")
        axes.flat[1].legend(fontsize=8)


def _figure_model_fcb(c: _Context, tt, fl, cf, zf, measured_fcb) -> None:
    """Fig 6.9: the FCB by the three model definitions, with the measured one."""
    rep, tag, label, figs = c.rep, c.tag, c.label, c.figs
    L, Lu = c.L, c.Lu
    with rep.figure(
        f"{tag}_model_fcb.png",
        f"{label}: FCB of the fitted model: trajectory type "
        f"(6.4.2), 99 % flux streamline, 1 % of the axis speed (cf. Fig. "
        f"{figs.get('fcb', '6.9')})",
        size=(6, 6),
    ) as (fig, ax):
        for (name, f), st in zip(
            (("trajectory type", tt), ("99 % flux", fl), ("1 % axis speed", cf)),
            ("C0-", "C1--", "C2:"),
        ):
            for k, v in enumerate(f.values()):
                ax.plot(L * v, zf, st, label=name if k == 0 else None)
        if measured_fcb is not None:
            ax.plot(L * measured_fcb[1], measured_fcb[0], "ks", label="measured")
        ax.set_xlabel(f"FCB offset from the outlet axis [{Lu}]")
        ax.set_ylabel("z [m]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)


def _figure_trajectories(c: _Context) -> None:
    """Fig 6.10: predicted trajectories from two levels."""
    levels, rep, tag, label = c.levels, c.rep, c.tag, c.label
    figs, z, geometry, wall = c.figs, c.z, c.geometry, c.wall
    B, h, inputs, L = c.B, c.h, c.inputs, c.L
    Lu = c.Lu
    # Fig 6.10: trajectories from two levels
    pick = [levels[len(levels) // 3], levels[-2] if len(levels) > 2 else levels[-1]]
    with rep.figure(
        f"{tag}_trajectories.png",
        f"{label}: predicted trajectories from levels "
        f"{pick[0]} and {pick[1]} (cf. Fig. {figs.get('paths', '6.10')})",
        size=(6, 6),
    ) as (fig, ax):
        for lv, col in zip(pick, ("C0", "C3")):
            zz = float(z[list(levels).index(lv)])
            if geometry.coordinates == "cartesian":
                s0 = np.linspace(*geometry.wall_offsets_m, 9)[1:-1]
            else:
                s0 = np.linspace(0, wall, 7)[:-1]
            p = predict(
                geometry, s0, np.full_like(s0, zz), B_m=B, top_layer_m=h, paths=True, **inputs
            )
            for path in p.paths:
                ax.plot(L * path[:, 0], path[:, 1], col + "-", lw=1)
        ax.set_xlabel(f"offset from the outlet axis [{Lu}]")
        ax.set_ylabel("z [m]")


def _figure_sensitivity(c: _Context, sensitivity, zf, numbers) -> None:
    """Figs 6.11-6.12: sensitivity of the trajectory-type FCB to B and h_t."""
    rep, tag, label, figs = c.rep, c.tag, c.label, c.figs
    B, h, thesis, geometry = c.B, c.h, c.thesis, c.geometry
    inputs, L, Lu = c.inputs, c.L, c.Lu
    # Figs 6.11-6.12: sensitivity of the trajectory-type FCB to B and h_t
    if sensitivity:
        sens = {}
        with rep.figure(
            f"{tag}_fcb_sensitivity.png",
            f"{label}: trajectory-type FCB for two B "
            f"(left) and two h_t (right) (cf. Figs {figs.get('sens', '6.11-6.12')})",
            size=(11, 5),
            ncols=2,
        ) as (fig, axes):
            for ax, par in zip(axes.flat, ("B_m", "top_layer_m")):
                for val in sensitivity[par]:
                    kw = {"B_m": B, "top_layer_m": h} | {par: val}
                    if thesis:
                        kw = {"B_m": thesis["B_m"], "top_layer_m": thesis["top_layer_m"]} | {
                            par: val
                        }
                    f = fcb_trajectory_type(geometry, zf, **kw, **inputs)
                    sens[f"{par}={val}"] = f
                    for k, v in enumerate(f.values()):
                        ax.plot(L * v, zf, label=(f"{par} = {val:g}" if k == 0 else None))
                ax.set_xlabel(f"FCB offset [{Lu}]")
                ax.set_ylabel("z [m]")
                ax.legend(fontsize=8)
                ax.grid(alpha=0.3)
        numbers["fcb_sensitivity"] = sens
