"""``silo thesis``: the chapter-3 analyses on the thesis's own data, each number beside the
thesis's, written as markdown + PNG figures + a JSON of every number.

So far the concentric tests BDC1-3 (Tables 3.3, 3.4, 3.6, 3.8) and the discharge-rate
comparison of 3.8; the eccentric, half-eccentric and full-scale datasets follow with their
transcriptions (issue 3).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from silo_io.mcap_contract import jsonable  # noqa: E402

from . import discharge_rate as dr  # noqa: E402
from .dilation import dilation, flowing_bulk_density  # noqa: E402
from .fcb_cov import cov_peak  # noqa: E402
from .fcb_inverted_v import inverted_v  # noqa: E402
from .fcb_jump import jump_rule  # noqa: E402
from .tracer_groups import times_or_total  # noqa: E402
from .thesis_data import (load_table_3_3, load_table_3_4, load_table_3_5,  # noqa: E402
                          load_table_3_6, load_table_3_7, read_data_file, ring_statistics)

#: Mean total discharge time of BDC1-3 (244, 249, 243 s, Table 3.3 caption), and 3.5.3's 246 s.
BDC_TOTAL_TIME_S = 246.0


def _finish(fig, ax, path: Path, xlabel: str, ylabel: str, title: str, grid: bool = True) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    if grid:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_residence_vs_radius(t, path: Path) -> None:
    """In the manner of Fig. 3.11: mean residence time against radius, per level."""
    fig, ax = plt.subplots(figsize=(7, 5))
    for lv in np.unique(t.level):
        m = (t.level == lv) & np.isfinite(t.residence_s)
        r = np.unique(t.offset_m[m])
        ax.plot(1000 * r, [t.residence_s[m & (t.offset_m == x)].mean() for x in r], "o-",
                label=f"level {lv} (z = {100 * lv} mm)")
    _finish(fig, ax, path, "radius r [mm]", "mean residence time [s]",
            "BDC1-3: mean residence time against radius (cf. Fig. 3.11)")


def _fig_inverted_v(t, res, path: Path) -> None:
    """In the manner of Fig. 3.12: residence time against initial height, two bands."""
    fig, ax = plt.subplots(figsize=(7, 5))
    tt = times_or_total(t, BDC_TOTAL_TIME_S)
    ax.scatter(1000 * t.z_m[res.core], tt[res.core], s=10, label="core (classified)")
    ax.scatter(1000 * t.z_m[~res.core], tt[~res.core], s=10, label="feeding zone (classified)")
    z = np.linspace(0.05, 0.85, 10)
    ax.plot(1000 * z, res.core_line[0] + res.core_line[1] * z, "C0-")
    ax.plot(1000 * z, res.feed_line[0] + res.feed_line[1] * z, "C1-")
    _finish(fig, ax, path, "initial height z [mm]", "residence time [s] (never left: total time)",
            "BDC1-3: inverted V (cf. Fig. 3.12)", grid=False)


def _fig_fcb(jr, iv, cp, t36, path: Path) -> None:
    """In the manner of Fig. 3.15: FCB by the three methods and the measured one."""
    fig, ax = plt.subplots(figsize=(6, 6))
    z = 1000 * jr.z_m
    ax.plot(1000 * t36["concentric_m"], 1000 * t36["z_m"], "ks-", label="measured (Table 3.6)")
    ax.plot(1000 * jr.fcb_m["radial"], z, "o--", label="jump rule")
    ax.plot(1000 * iv.fcb_m["radial"], z, "^--", label="inverted V")
    ax.errorbar(1000 * cp.fcb_m["radial"], z, xerr=30, fmt="d", capsize=3, label="CoV peak (60 mm band)")
    ax.set_xlim(0, 325)
    _finish(fig, ax, path, "FCB radius [mm]", "z [mm]", "BDC1-3: fully developed FCB (cf. Fig. 3.15)")


def run_thesis_report(out_dir: str | Path) -> Path:
    """Write ``report.md``, figures and ``report.json`` into ``out_dir``; returns report.md."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = load_table_3_3()
    numbers: dict = {}
    md = ["# Thesis data: chapter 3 analyses (concentric tests BDC1-3)", "",
          "Every thesis value beside ours; sources and corrections: `docs/thesis_data.md`.", ""]

    # Table 3.4 self-check
    ref, ours = load_table_3_4(), ring_statistics(t, ddof=1)
    rows = [(k, v, ours[k], 100 * (ours[k] - v) / v) for k, v in sorted(ref.items())]
    off = [r for r in rows if abs(r[3]) > 2]
    numbers["table_3_4"] = [{"level": k[0], "statistic": k[1], "circle": k[2], "thesis": v,
                             "ours": o, "diff_pct": d} for k, v, o, d in rows]
    md += ["## Table 3.4 recomputed from Table 3.3", "",
           f"{len(rows) - len(off)} of {len(rows)} cells within 2 %. Cells differing by more:", "",
           "| level | statistic | circle | thesis | ours | difference |", "|---|---|---|---|---|---|"]
    md += [f"| {k[0]} | {k[1]} | {k[2]} | {v:g} | {o:.2f} | {d:+.1f} % |" for k, v, o, d in off]

    # FCB
    jr, iv, cp = jump_rule(t, BDC_TOTAL_TIME_S), inverted_v(t, BDC_TOTAL_TIME_S), cov_peak(t)
    t36 = load_table_3_6()
    md += ["", "## Fully developed FCB against Table 3.6", "", "![FCB](fcb_methods.png)", "",
           "| z [mm] | Table 3.6 [mm] | jump rule | diff | inverted V | diff | CoV peak | diff |",
           "|---|---|---|---|---|---|---|---|"]
    fcb_rows = []
    for k, z in enumerate(t36["z_m"]):
        vals = [jr.fcb_m["radial"][k], iv.fcb_m["radial"][k], cp.fcb_m["radial"][k]]
        meas = t36["concentric_m"][k]
        cells = []
        for v in vals:
            cells += ["-", "-"] if not math.isfinite(v) else [f"{1000 * v:.1f}", f"{1000 * (v - meas):+.1f}"]
        md.append(f"| {1000 * z:.0f} | {1000 * meas:.1f} | " + " | ".join(cells) + " |")
        fcb_rows.append({"z_m": z, "table_3_6_m": meas, "jump_rule_m": vals[0],
                         "inverted_v_m": vals[1], "cov_peak_m": vals[2]})
    numbers["fcb"] = fcb_rows
    _fig_fcb(jr, iv, cp, t36, out / "fcb_methods.png")
    _fig_residence_vs_radius(t, out / "residence_vs_radius.png")
    _fig_inverted_v(t, iv, out / "inverted_v.png")
    md += ["", "![residence vs radius](residence_vs_radius.png) ![inverted V](inverted_v.png)"]

    # eccentric tests: distances from the outlet axis (assumed template angles, docs)
    md += ["", "## Eccentric tests: FCB as distance from the outlet axis", "",
           "Table 3.6 gives an equivalent radius for the fully eccentric FCB; the methods give "
           "distances from the outlet axis along the template's radial lines, so the comparison "
           "is indicative. Half eccentric: no measured FCB in the thesis.", "",
           "| test | z [mm] | Table 3.6 eccentric [mm] | jump rule | inverted V | CoV peak |",
           "|---|---|---|---|---|---|"]
    numbers["eccentric_fcb"] = []
    for label, tab, T in (("BDE1-2", load_table_3_5(), 218.0), ("BDH1-2", load_table_3_7(), 232.5)):
        j, v, c = jump_rule(tab, T), inverted_v(tab, T), cov_peak(tab)
        for k, z in enumerate(j.z_m[:5]):
            meas = t36["eccentric_m"][k] if label == "BDE1-2" else float("nan")
            vals = [j.fcb_m["radial"][k], v.fcb_m["radial"][k], c.fcb_m["radial"][k]]
            cells = ["-" if not math.isfinite(x) else f"{1000 * x:.0f}" for x in vals]
            md.append(f"| {label} | {1000 * z:.0f} | "
                      f"{'-' if not math.isfinite(meas) else f'{1000 * meas:.1f}'} | " + " | ".join(cells) + " |")
            numbers["eccentric_fcb"].append({"tests": label, "z_m": z, "table_3_6_m": meas,
                                             "jump_rule_m": vals[0], "inverted_v_m": vals[1],
                                             "cov_peak_m": vals[2]})

    # dilation
    _, d_rows, _ = read_data_file("table_3_8_dilation.csv")
    md += ["", "## Dilation (Table 3.8)", "", "| t [s] | thesis [%] | ours [%] |", "|---|---|---|"]
    dil = []
    for r in d_rows:
        p = 100 * dilation(float(r["q_exit_cm3"]), float(r["q_cone_cm3"]), float(r["q_flow_cm3"]))
        dil.append({"t_s": float(r["time_s"]), "thesis_pct": float(r["dilation_pct"]), "ours_pct": p})
        md.append(f"| {r['time_s']} | {r['dilation_pct']} | {p:.1f} |")
    rho = flowing_bulk_density(554.7, np.mean([x["ours_pct"] for x in dil]) / 100)
    md += ["", f"Flowing bulk density from the mean dilation: {rho:.1f} kg/m^3 (thesis 456.5)."]
    numbers["dilation"] = dil

    # discharge rates
    D, x, rs, beta, q = 0.065, 0.0033, 1060.0, 34.0, 4.97e-4
    rb = 0.52 * rs
    preds = {"Deming-Mehring (3.1)": dr.deming_mehring(D, x, rb, beta),
             "Fowler-Glastonbury (3.3)": dr.fowler_glastonbury(D, x, rb),
             "Beverloo (3.4)": dr.beverloo(D, x, rb),
             "Brown-Richards (3.5)": dr.brown_richards(D, x, rs),
             "Harmens (3.6)": dr.harmens(D, x, rs, beta),
             "Al-Din-Gunn (3.7), pi/4 for D/4": dr.al_din_gunn(D, x, rb) * math.pi / D}
    md += ["", "## Discharge rate (3.8): predicted vs measured 4.97e-4 m^3/s", "",
           "| correlation | predicted [m^3/s] | difference |", "|---|---|---|"]
    numbers["discharge"] = {}
    for name, W in preds.items():
        Q = dr.semicircle_volume_rate(W, rb)
        numbers["discharge"][name] = {"predicted_m3_s": Q, "diff_pct": 100 * (Q - q) / q}
        md.append(f"| {name} | {Q:.3e} | {100 * (Q - q) / q:+.1f} % |")

    (out / "report.json").write_text(json.dumps(jsonable(numbers), indent=1) + "\n")
    path = out / "report.md"
    path.write_text("\n".join(md) + "\n")
    return path
