"""The regime report: measured regimes against the thesis's, as a table and a figure, and the
calibration report of ``silo calibrate``.

The table compares, per run, the FCB half-width at the standard heights (displacement and 1 %
relative-speed definitions) with Table 3.6, the effective B over the particle diameter with
the thesis's 2 (§6.3), the converging zone's B(z) as ``B0 (1 + g z)`` with the thesis's
constant 6.6 mm (§6.3), the dead-zone angle with 34 deg (§3.3.3), the stagnant share, the
wall/axis speed and the discharge rate; the figure draws the channel half-width against
height (each truth definition) beside Table 3.6, and B(z) beside the thesis's B and the B
that Table 3.6's FCB asks of the kinematic model (``B_for_fcb_halfwidth``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.models.kinematic_fcb import B_for_fcb_halfwidth
from analysis.validation.regime import (
    THESIS_B_M,
    THESIS_B_OVER_D,
    THESIS_FCB_RADIUS_M,
    THESIS_LEVELS_M,
    THESIS_RATE_RATIO_ECC_CONC,
    THESIS_REPOSE_DEG,
    Regime,
)
from silo_io.fcb_definitions import TRACED_EQUIVALENT
from silo_io.mcap_contract import FCB_DEFINITIONS

DEFINITIONS = FCB_DEFINITIONS  # the truth definitions of the MCAP contract


def _mm(v) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{1000 * v:.0f}"


def _n(v, fmt="{:.2f}") -> str:
    return "-" if v is None or not np.isfinite(v) else fmt.format(v)


def regime_table(regimes: list[Regime]) -> list[str]:
    """Markdown rows: one per run, then the thesis's row (Table 3.6, §6.3, §3.3.3).

    Parameters
    ----------
    regimes : each run's :class:`~analysis.validation.regime.Regime`

    Returns
    -------
    list of str
    """
    z = regimes[0].z_m if regimes else np.asarray(THESIS_LEVELS_M)
    zh = " / ".join(f"{1000 * v:.0f}" for v in z)
    lines = [
        f"| run | FCB half-width, displacement [mm] at z = {zh} mm | FCB half-width, 1 % "
        f"speed [mm] | axis to wall [mm] | B/d | B(z) = B0 (1 + g z): B0 [mm], g [1/m] | "
        f"repose [deg] | stagnant | wall/axis speed | rate [m^2/s] (CoV over 1 s) | jam |",
        "|---" * 11 + "|",
    ]
    for r in regimes:
        B0, g = r.B_linear()
        lines.append(
            f"| {r.name} | {' / '.join(_mm(v) for v in r.fcb_halfwidth_m['displacement'])} | "
            f"{' / '.join(_mm(v) for v in r.fcb_halfwidth_m['relative_speed'])} | "
            f"{_mm(r.half_width_m)} | {_n(r.B_eff_converging_m / r.diameter_m)} | "
            f"{_n(1000 * B0, '{:.1f}')}, {_n(g, '{:.1f}')} | {_n(r.repose_deg, '{:.1f}')} | {_n(r.stagnant_fraction)} | "
            f"{_n(float(np.nanmean(r.wall_over_axis)) if np.isfinite(r.wall_over_axis).any() else np.nan, '{:.3f}')} | "
            f"{_n(r.rate_m2_per_s, '{:.4f}')} ({_n(r.rate_cov)}) | {'yes' if r.jammed else 'no'} |"
        )
    tz = np.asarray(THESIS_LEVELS_M)
    at = np.interp(z, tz, THESIS_FCB_RADIUS_M, left=np.nan, right=np.nan)
    lines.append(
        f"| thesis (Table 3.6 at the same z; §6.3; §3.3.3) | "
        f"{' / '.join(_mm(v) for v in at)} | - | 325 | "
        f"{THESIS_B_OVER_D:.0f} | {1000 * THESIS_B_M:.1f}, 0 | {THESIS_REPOSE_DEG:.0f} | - | ~0 | "
        "- | no |"
    )
    return lines


def regime_figure(regimes: list[Regime], path: Path, labels: list[str] | None = None) -> Path:
    """Channel half-width against height (each definition, one colour per run) beside Table 3.6,
    in mm and as a fraction of the axis-to-wall distance.

    Parameters
    ----------
    regimes : each run's :class:`~analysis.validation.regime.Regime`
    path : the PNG to write
    labels : a legend label per run (default: the run's name)

    Returns
    -------
    pathlib.Path
        ``path``
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 5), sharey=True)
    styles = {
        "displacement": "-",
        "relative_speed": "--",
        "absolute_speed": ":",
        TRACED_EQUIVALENT.name: "-.",
    }
    for k, r in enumerate(regimes):
        c = f"C{k % 10}"
        lab = labels[k] if labels else r.name
        for dname, ls in styles.items():
            hw = r.fcb_profile_m.get(dname)
            if hw is None:
                continue
            ok = np.isfinite(hw) & (r.profile_z_m < 0.95 * r.fill_height_m)
            kw = {"label": lab} if dname == "displacement" else {}
            axes[0].plot(1000 * hw[ok], 1000 * r.profile_z_m[ok], ls, color=c, lw=1.3, **kw)
            axes[1].plot(hw[ok] / r.half_width_m, 1000 * r.profile_z_m[ok], ls, color=c, lw=1.3)
        if len(r.B_profile_m):
            axes[2].plot(1000 * r.B_profile_m, 1000 * r.B_profile_z_m, "o-", color=c, ms=3, lw=1)
    tz = 1000 * np.asarray(THESIS_LEVELS_M)
    axes[0].plot(1000 * np.asarray(THESIS_FCB_RADIUS_M), tz, "ks", ms=7, label="Table 3.6")
    axes[0].fill_betweenx(
        tz,
        750 * np.asarray(THESIS_FCB_RADIUS_M),
        1250 * np.asarray(THESIS_FCB_RADIUS_M),
        color="k",
        alpha=0.1,
        label="Table 3.6 +- 25 %",
    )
    axes[1].plot(np.asarray(THESIS_FCB_RADIUS_M) / 0.325, tz, "ks", ms=7)
    axes[2].axvline(1000 * THESIS_B_M, color="k", lw=1, label="thesis B = 6.6 mm (§6.3)")
    B36 = B_for_fcb_halfwidth(np.asarray(THESIS_FCB_RADIUS_M), np.asarray(THESIS_LEVELS_M))
    axes[2].plot(1000 * B36, tz, "ks", ms=7, label="B that Table 3.6 asks (1 % speed)")
    axes[2].set_xlabel("effective B in the converging zone [mm]")
    axes[2].legend(fontsize=7, loc="upper right")
    axes[0].set_xlabel("FCB half-width [mm]")
    axes[1].set_xlabel("FCB half-width / axis-to-wall distance [-]")
    axes[0].set_ylabel("z [mm]")
    axes[1].axvline(1.0, color="0.5", lw=0.8)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[1].set_title(
        "solid: displacement, dashed: 1 % speed, dotted: d/s, dash-dot: traced-equivalent",
        fontsize=8,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _ms(vals, fmt="{:.2f}") -> str:
    v = np.asarray([x for x in vals if x is not None and np.isfinite(x)], float)
    if not len(v):
        return "-"
    return fmt.format(v.mean()) + (" ± " + fmt.format(v.std(ddof=1)) if len(v) > 1 else "")


def write_calibration_report(
    out: Path, cal, proxy: list, full: list, best, wall_s: float, missing: list[str] | None = None
) -> Path:
    """``calibration.md``, ``regime.png`` and ``calibration.json`` of a calibration.

    Parameters
    ----------
    out : the output folder
    cal : the calibration (:class:`silo.calibration_spec.Calibration`)
    proxy, full : the points of each stage (``params``, ``loss``, ``runs`` (a :class:`Regime` a
        seed), ``companions``, ``parts``)
    best : the full point with the lowest mean loss
    wall_s : the calibration's wall time [s]
    missing : runs not in the cache (a ``--cached-only`` replay)

    Returns
    -------
    pathlib.Path
        ``calibration.md``
    """
    import json

    cands = [p.runs[0] for p in full if p.runs]
    regime_figure(
        cands,
        out / "regime.png",
        labels=[f"trial {p.trial} (loss {p.loss:.2g})" for p in full if p.runs],
    )
    lines = _calibration_header(cal, proxy, full, wall_s, missing)
    lines += _best_point_lines(best)
    lines += _full_stage_lines(full)
    lines += _proxy_stage_lines(proxy)
    (out / "calibration.md").write_text("\n".join(lines) + "\n")
    (out / "calibration.json").write_text(
        json.dumps(
            _calibration_record(cal, proxy, full, best, wall_s, missing), indent=1, default=float
        )
    )
    return out / "calibration.md"


def _calibration_header(cal, proxy: list, full: list, wall_s: float, missing) -> list[str]:
    """Title, stages, wall time and targets; the runs left out of a cache-only report."""
    lines = [
        f"# Calibration {cal.name}",
        "",
        f"Base scenario `{cal.base_scenario}`; {len(proxy)} proxy points "
        f"(overrides {dict(cal.proxy.overrides)}, seeds {list(cal.proxy.seeds)}), "
        f"{len(full)} full points on seeds {list(cal.full.seeds)}; "
        f"wall time {wall_s / 60:.1f} min. Targets (value, tolerance, weight): "
        + "; ".join(
            f"{t.kind} {_target_value(t)}"
            f" ± {t.tolerance}{' (relative)' if t.kind == 'fcb_halfwidth' else ''}"
            f" x{t.weight}"
            for t in cal.targets
        ),
        "",
    ]
    if missing:
        lines += [
            f"**Report from the cache only** (`--cached-only`): {len(missing)} run(s) of "
            f"this calibration were not made and are left out: "
            + ", ".join(f"`{k}`" for k in missing)
            + ".",
            "",
        ]
    return lines


def _best_point_lines(best) -> list[str]:
    """The best point's parameters and loss, its regime table and its companions."""
    lines = [
        "## Best point",
        "",
        f"Trial {best.trial}: "
        + ", ".join(
            f"`{k}` = {v:.4g}" if isinstance(v, float) else f"`{k}` = {v}"
            for k, v in best.params.items()
        )
        + f"; loss {_ms(best.losses)} over {len(best.losses)} seeds. Its scenario is "
        f"`best.toml`.",
        "",
    ]
    lines += regime_table(best.runs)
    return lines + ["", _companion_line(best), ""]


def _full_stage_lines(full: list) -> list[str]:
    """One row per full-stage candidate: loss, FCB error, B/d, repose, rate ratio, jams."""
    lines = [
        "## Full-stage candidates",
        "",
        "| trial | parameters | loss (mean ± sd over seeds) | FCB error [tol] | B/d | "
        "repose [deg] | rate ratio | jams |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for p in full:
        rr = [pp.get("rate_ratio") for pp in p.parts]
        lines.append(
            f"| {p.trial} | {_params(p.params)} | {_ms(p.losses)} | "
            f"{_ms([pp.get('fcb_halfwidth') for pp in p.parts])} | "
            f"{_ms([_b(r) for r in p.runs])} | {_ms([r.repose_deg for r in p.runs], '{:.1f}')} | "
            f"{_ms(_ratios(p))} | {sum(bool(r.jammed) for r in p.runs)}/{len(p.runs)} |"
            if rr
            else f"| {p.trial} | {_params(p.params)} | {_ms(p.losses)} | | | | | |"
        )
    return lines + ["", "![regime](regime.png)", ""]


def _proxy_stage_lines(proxy: list) -> list[str]:
    """One row per proxy trial: loss, displacement FCB half-widths, B/d, repose, jam."""
    lines = [
        "## Proxy trials",
        "",
        "| trial | parameters | loss | FCB half-width [mm] | B/d | repose [deg] | jam |",
        "|---|---|---|---|---|---|---|",
    ]
    for p in sorted(proxy, key=lambda q: q.trial):
        r = p.runs[0]
        fcb = " / ".join(_mm(v) for v in r.fcb_halfwidth_m["displacement"])
        lines.append(
            f"| {p.trial} | {_params(p.params)} | {p.loss:.3g} | {fcb} | {_b(r):.2f} | "
            f"{_n(r.repose_deg, '{:.1f}')} | {'yes' if r.jammed else 'no'} |"
        )
    return lines


def _calibration_record(cal, proxy: list, full: list, best, wall_s: float, missing) -> dict:
    """Everything ``calibration.json`` keeps: the best point with its runs, every stage's points."""

    def trial(p) -> dict:  # a point without its runs
        return {"trial": p.trial, "params": p.params, "losses": p.losses, "parts": p.parts}

    return {
        "calibration": cal.name,
        "best": {
            "trial": best.trial,
            "params": best.params,
            "losses": best.losses,
            "runs": [r.to_dict() for r in best.runs],
            "companions": {k: [r.to_dict() for r in v] for k, v in best.companions.items()},
        },
        "full": [trial(p) for p in full],
        "proxy": [trial(p) for p in proxy],
        "wall_s": wall_s,
        "missing_runs": missing or [],
    }


def _target_value(t) -> str:
    if t.kind == "channel_profile":
        return " / ".join(f"{v:.2f}" for v in t.value) + f" of the half width ({t.definition})"
    if t.kind == "regime_number":
        return f"{t.value:.3g} ({t.definition})"
    if t.kind != "fcb_halfwidth":
        return f"{t.value:.3g}"
    mm = " / ".join(f"{1000 * v:.0f}" for v in t.value)
    return f"{mm} mm{' (Table 3.6)' if tuple(t.value) == THESIS_FCB_RADIUS_M else ''}"


def _b(r: Regime) -> float:
    """The run's effective B over the particle diameter [-]."""
    return r.B_eff_converging_m / r.diameter_m


def _ratios(p) -> list[float]:
    out = []
    for runs in p.companions.values():
        for base, comp in zip(p.runs, runs):
            out.append(comp.rate_m2_per_s / base.rate_m2_per_s)
    return out


def _companion_line(best) -> str:
    if not best.companions:
        return "No companion runs."
    parts = []
    for name, runs in best.companions.items():
        parts.append(
            f"{name}/base discharge rate {_ms(_ratios(best))} (thesis, §3.10: "
            f"{THESIS_RATE_RATIO_ECC_CONC:.2f}); {name} jams "
            f"{sum(bool(r.jammed) for r in runs)}/{len(runs)}"
        )
    return "; ".join(parts) + "."


def _params(params: dict) -> str:
    return ", ".join(
        f"{k.split('.')[-1]} {v:.3g}" if isinstance(v, float) else f"{k.split('.')[-1]} {v}"
        for k, v in params.items()
    )
