"""``silo thesis``: every analysis of this package on the thesis's own data, each number beside
the thesis's, written as ``report.md`` + PNG figures + ``report.json`` (every number).

Sections: the transcription self-checks (Tables 3.2, 3.4, 4.3, 5.2, 8.1, Eq. (6.3)); the three FCB
methods on the concentric (BDC1-3), fully eccentric (BDE1-2), half eccentric (BDH1-2) and
full-scale (PCB) data; dilation (Table 3.8); discharge-rate correlations (§3.8); the engineering
model of chapters 5-6 fitted to the model silo and to Test PCB; the inverse analysis of chapters
7-8 on Table 8.1, by the thesis's single paths and by stream tubes.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from analysis.core.geometry import geometry_of
from analysis.methods import discharge_rate as dr
from analysis.methods.dilation import dilation, flowing_bulk_density
from analysis.report.inverse import inverse_section
from analysis.report.kinematic import kinematic_section
from analysis.report.residence import dataset_section
from analysis.report.tools import Report, fmt
from analysis.thesis.checks import (
    compare_cells,
    pcb_volume_checks,
    recompute_table_4_3,
    recompute_table_8_1,
    table_3_2_from_3_1,
    table_5_2_from_5_1,
    table_8_1_as_cells,
)
from analysis.thesis.loaders import (
    front_wall_position,
    load_table_3_3,
    load_table_3_4,
    load_table_3_5,
    load_table_3_6,
    load_table_3_7,
    read_data_file,
    ring_statistics,
)
from analysis.thesis.tables import (
    load_table_4_2,
    load_table_4_3,
    load_table_8_1,
    pcb_discharge_rate_m3_s,
    thesis_facts,
)

#: Mean total discharge time of BDC1-3 (244, 249, 243 s, Table 3.3 caption), and 3.5.3's 246 s.
BDC_TOTAL_TIME_S = 246.0


def _checks_section(rep: Report, bdc) -> None:
    rep.section(
        "Transcription self-checks",
        "Each thesis summary recomputed from our transcription of its source table; "
        "cells beyond 2 % are explained in `docs/thesis_data.md`.",
    )
    _check_table_3_4(rep, bdc)
    _check_table_4_3(rep)
    _check_table_8_1(rep, bdc)
    _check_derived_tables(rep)
    _check_pcb_volume(rep)


def _check_table_3_4(rep: Report, bdc) -> None:
    """Table 3.4 (ring statistics) recomputed from Table 3.3."""
    ref, ours = load_table_3_4(), ring_statistics(bdc, ddof=1)
    rows = compare_cells(ref, ours)
    off = [r for r in rows if not r["ok"]]
    rep.numbers["table_3_4"] = [
        {
            "level": r["key"][0],
            "statistic": r["key"][1],
            "circle": r["key"][2],
            "thesis": r["thesis"],
            "ours": r["ours"],
            "diff_pct": r["diff_pct"],
        }
        for r in rows
    ]
    rep.md += [
        f"**Table 3.4 from Table 3.3:** {len(rows) - len(off)} of {len(rows)} cells "
        "within 2 %. Cells differing by more:",
        "",
    ]
    rep.table(
        ["level", "statistic", "circle", "thesis", "ours", "difference"],
        [
            [
                *r["key"][:1],
                r["key"][1],
                r["key"][2],
                f"{r['thesis']:g}",
                fmt(r["ours"], ".2f"),
                fmt(r["diff_pct"], "+.1f") + " %",
            ]
            for r in off
        ],
    )


def _check_table_4_3(rep: Report) -> None:
    """Table 4.3 recomputed from Table 4.2, with the bound rounding Table 4.2 can explain."""
    ours43, bound = recompute_table_4_3(load_table_4_2())
    rows = compare_cells(load_table_4_3(), ours43)
    rep.numbers["table_4_3"] = rows
    off = [r for r in rows if not r["ok"]]
    rep.md += [
        f"**Table 4.3 from Table 4.2:** {len(rows) - len(off)} of {len(rows)} cells "
        "within 2 %. The others, with the largest change rounding Table 4.2 to 0.01 hr "
        "can make:",
        "",
    ]
    rep.table(
        ["level", "statistic", "ring", "thesis", "ours", "difference", "rounding bound [points]"],
        [
            [
                r["key"][0],
                r["key"][1],
                r["key"][2],
                f"{r['thesis']:g}",
                fmt(r["ours"] / (3600 if r["key"][1] == "average" else 1), ".3f"),
                fmt(r["diff_pct"], "+.1f") + " %",
                fmt(bound.get(r["key"]), ".2f"),
            ]
            for r in off
        ],
    )


def _check_table_8_1(rep: Report, bdc) -> None:
    """Table 8.1 (mean residence time per ring) recomputed from Table 3.3."""
    rows = compare_cells(table_8_1_as_cells(load_table_8_1()), recompute_table_8_1(bdc))
    rep.numbers["table_8_1"] = rows
    off = [r for r in rows if not r["ok"]]
    rep.md += [
        f"**Table 8.1 from Table 3.3:** {len(rows) - len(off)} of {len(rows)} cells "
        "within 2 %. Cells differing by more (ring 0 = centre, ring k at r = 60 k mm):",
        "",
    ]
    rep.table(
        ["level", "ring", "thesis [s]", "ours [s]", "difference"],
        [
            [
                r["key"][0],
                r["key"][1],
                f"{r['thesis']:g}",
                fmt(r["ours"], ".2f"),
                fmt(r["diff_pct"], "+.1f") + " %",
            ]
            for r in off
        ],
    )


def _check_derived_tables(rep: Report) -> None:
    """Tables 3.2 and 5.2, derived in the thesis from Tables 3.1 and 5.1."""
    for title, (printed, ours), scale in (
        ("Table 3.2 from Table 3.1", table_3_2_from_3_1(), 1000),
        ("Table 5.2 (k) from Table 5.1", table_5_2_from_5_1(), 1),
    ):
        rows = compare_cells(printed, ours)
        rep.numbers[title] = rows
        rep.md += [f"**{title}:**", ""]
        rep.table(
            ["cell", "thesis", "ours", "difference"],
            [
                [
                    r["key"],
                    fmt(r["thesis"], ".3g", 1 if "cov" in str(r["key"]) else scale),
                    fmt(r["ours"], ".3g", 1 if "cov" in str(r["key"]) else scale),
                    fmt(r["diff_pct"], "+.1f") + " %",
                ]
                for r in rows
            ],
        )


def _check_pcb_volume(rep: Report) -> None:
    """Test PCB's remaining-volume polynomial, Eq. (6.3), against the thesis's text."""
    rows = pcb_volume_checks()
    rep.numbers["pcb_volume_checks"] = rows
    rep.md += ["**Test PCB's remaining-volume polynomial Eq. (6.3) against the text:**", ""]
    rep.table(
        ["check", "text", "Eq. (6.3)/Eq. (6.4)", "difference"],
        [
            [
                r["what"],
                fmt(r["thesis"], ".2f"),
                fmt(r["ours"], ".2f"),
                fmt(r["diff_pct"], "+.1f") + " %",
            ]
            for r in rows
        ],
    )


def _model_silo_sections(rep: Report, bdc) -> None:
    t36 = load_table_3_6()
    rep.section("Concentric tests BDC1-3 (half cylinder): FCB against Table 3.6")
    num = dataset_section(
        rep,
        "BDC",
        "BDC1-3",
        bdc,
        BDC_TOTAL_TIME_S,
        {
            "tests": "3.9",
            "radial": "3.11",
            "front": "3.9",
            "height": "3.12",
            "zones": "3.13",
            "cov": "3.14",
            "fcb": "3.15",
        },
        measured=(t36["z_m"], t36["concentric_m"]),
        measured_label="Table 3.6",
        front_wall=front_wall_position,
    )
    m = num.columns
    rep.numbers["fcb"] = [
        {
            "z_m": t36["z_m"][k],
            "table_3_6_m": t36["concentric_m"][k],
            "jump_rule_m": m["jump rule"].fcb_m[k],
            "inverted_v_m": m["inverted V"].fcb_m[k],
            "cov_peak_m": m["CoV peak"].fcb_m[k],
        }
        for k in range(5)
    ]
    f = thesis_facts()["model_silo"]
    rep.section(
        "Fully eccentric tests BDE1-2",
        "Distances from the outlet axis along the template's radial lines (assumed "
        "angles, `docs/thesis_data.md`); Table 3.6 gives an *equivalent radius* of the "
        "eccentric FCB, so the comparison is indicative.",
    )
    dataset_section(
        rep,
        "BDE",
        "BDE1-2",
        load_table_3_5(),
        float(np.mean(f["discharge_time_bde_s"])),
        {
            "tests": "3.22",
            "radial": "3.23",
            "front": "3.25",
            "height": "3.26",
            "zones": "3.27",
            "cov": "3.23",
            "fcb": "3.28",
        },
        measured=(t36["z_m"], t36["eccentric_m"]),
        measured_label="Table 3.6 eccentric",
        front_wall=front_wall_position,
    )
    rep.section("Half eccentric tests BDH1-2", "The thesis gives no measured FCB here.")
    dataset_section(
        rep,
        "BDH",
        "BDH1-2",
        load_table_3_7(),
        float(np.mean(f["discharge_time_bdh_s"])),
        {
            "tests": "3.35",
            "radial": "3.36",
            "front": "3.38",
            "height": "3.39",
            "zones": "3.40",
            "cov": "3.36",
            "fcb": "3.41",
        },
        front_wall=front_wall_position,
    )


def _full_scale_section(rep: Report) -> None:
    f = thesis_facts()["full_scale_silo"]
    # An undetected PCB marker either stayed in the silo or left unseen beside another §4.4:
    # it is no evidence of staying, so the methods use the detected markers only, as 4.5.2
    # does (level 2's four centre markers were all missed, yet the centre left first).
    full = load_table_4_2()
    pcb = full.select(np.isfinite(full.residence_s))
    rep.section(
        "Full-scale test PCB (Chapter 4)",
        "Level heights: Levels 3 and 5 from the text (2.60, 4.84 m), the others "
        f"assumed (`thesis_facts.toml`). Times in hours. Only the {len(pcb)} detected "
        "markers are used: an undetected one may have left unseen §4.4, so it is not counted "
        "as having stayed.",
    )
    num = dataset_section(
        rep,
        "PCB",
        "Test PCB",
        pcb,
        f["discharge_time_s"],
        {"radial": "4.9", "height": "4.9", "zones": "4.11", "cov": "4.10", "fcb": "4.11"},
        unit=1.0,
        unit_name="m",
        time_scale=3600.0,
        time_unit="hr",
    )
    # the thesis's reading (4.5.2.3): largest jumps between adjacent rings' mean times
    means = {}
    for lv in range(1, 8):
        for ring in range(1, 6):
            m = (pcb.level == lv) & (pcb.ring == ring) & np.isfinite(pcb.residence_s)
            means[(lv, ring)] = pcb.residence_s[m].mean() / 3600 if m.any() else math.nan
    thesis = {1: (2, 3, 3.28), 2: (3, 4, 2.22), 3: (3, 4, 1.93)}
    rows, out = [], []
    for lv, (a, b, jump) in thesis.items():
        ours = means[(lv, b)] - means[(lv, a)]
        out.append({"level": lv, "rings": (a, b), "thesis_hr": jump, "ours_hr": ours})
        rows.append(
            [lv, f"{a}-{b}", jump, fmt(ours, ".2f"), fmt(100 * (ours - jump) / jump, "+.1f") + " %"]
        )
    rep.md += ["Largest difference between adjacent rings' mean times (4.5.2.3):", ""]
    rep.table(["level", "rings", "thesis [hr]", "ours [hr]", "difference"], rows)
    jr = num.columns["jump rule"]
    rep.numbers["pcb_jumps"] = out
    peaks = num.methods["CoV peak"].peak_m["radial"]
    rep.numbers["pcb_cov_peaks_m"] = peaks
    rep.md += [
        f"Jump rule (one third of {f['discharge_time_s'] / 3600:.1f} hr): FCB between rings "
        f"at levels {[lv for lv in range(1, 8) if lv not in jr.no_answer]} (the thesis reads "
        "levels 1-3 only, by the largest difference). CoV peaks (thesis: r = 0.921 m at "
        "levels 4-6, no clear peak at 7): ours at "
        + ", ".join(f"level {lv}: {p:.3f} m" for lv, p in zip(range(1, 8), peaks)),
        "",
    ]


def _dilation_and_rates(rep: Report) -> None:
    _, d_rows, _ = read_data_file("table_3_8_dilation.csv")
    rep.section("Dilation (Table 3.8, 3.9)")
    dil = []
    for r in d_rows:
        p = 100 * dilation(float(r["q_exit_cm3"]), float(r["q_cone_cm3"]), float(r["q_flow_cm3"]))
        dil.append(
            {"t_s": float(r["time_s"]), "thesis_pct": float(r["dilation_pct"]), "ours_pct": p}
        )
    rep.table(
        ["t [s]", "thesis [%]", "ours [%]", "difference [points]"],
        [
            [
                d["t_s"],
                d["thesis_pct"],
                fmt(d["ours_pct"]),
                fmt(d["ours_pct"] - d["thesis_pct"], "+.1f"),
            ]
            for d in dil
        ],
    )
    rho = flowing_bulk_density(554.7, np.mean([x["ours_pct"] for x in dil]) / 100)
    rep.md += [f"Flowing bulk density from the mean dilation: {rho:.1f} kg/m^3 (thesis 456.5).", ""]
    rep.numbers["dilation"] = dil
    with rep.figure(
        "dilation.png", "Dilation of the flowing solid against time (cf. Fig. 3.47)", size=(6, 4)
    ) as (fig, ax):
        ax.plot([d["t_s"] for d in dil], [d["thesis_pct"] for d in dil], "ks-", label="Table 3.8")
        ax.plot(
            [d["t_s"] for d in dil], [d["ours_pct"] for d in dil], "o--", label="ours Eq. (3.11)"
        )
        ax.set_xlabel("time [s]")
        ax.set_ylabel("dilation psi [%]")
        ax.set_ylim(0, 25)
        ax.legend()

    f = thesis_facts()["model_silo"]
    D, x, rs, beta, q = (
        f["outlet_diameter_m"],
        f["particle_size_m"],
        1060.0,
        f["angle_of_repose_deg"],
        f["discharge_rate_concentric_m3_s"],
    )
    rb = 0.52 * rs
    preds = {
        "Deming-Mehring Eq. (3.1)": dr.deming_mehring(D, x, rb, beta),
        "Fowler-Glastonbury Eq. (3.3)": dr.fowler_glastonbury(D, x, rb),
        "Beverloo Eq. (3.4)": dr.beverloo(D, x, rb),
        "Brown-Richards Eq. (3.5)": dr.brown_richards(D, x, rs),
        "Harmens Eq. (3.6)": dr.harmens(D, x, rs, beta),
        "Al-Din-Gunn Eq. (3.7), pi/4 for D/4": dr.al_din_gunn(D, x, rb) * math.pi / D,
    }
    rep.section(
        "Discharge rate (§3.8): predicted against the measured 4.97e-4 m^3/s",
        "Semicircular outlet: 80 % of half the circular-outlet rate (the thesis's rule); "
        "x = 3.3 mm.",
    )
    rep.numbers["discharge"] = {}
    for name, W in preds.items():
        Q = dr.semicircle_volume_rate(W, rb)
        rep.numbers["discharge"][name] = {"predicted_m3_s": Q, "diff_pct": 100 * (Q - q) / q}
    rep.table(
        ["correlation", "predicted [m^3/s]", "difference"],
        [
            [n, f"{v['predicted_m3_s']:.3e}", fmt(v["diff_pct"], "+.1f") + " %"]
            for n, v in rep.numbers["discharge"].items()
        ],
    )
    with rep.figure(
        "discharge_rates.png", "Measured and predicted discharge rates (cf. Fig. 3.46)", size=(7, 4)
    ) as (fig, ax):
        names = list(rep.numbers["discharge"])
        ax.barh(names, [1e4 * v["predicted_m3_s"] for v in rep.numbers["discharge"].values()])
        ax.axvline(1e4 * q, color="k", ls="--", label="measured 4.97e-4 m^3/s")
        ax.set_xlabel("volumetric discharge rate [1e-4 m^3/s]")
        ax.legend(fontsize=8)


def _engineering_model_sections(rep: Report, bdc) -> None:
    ms, fs = thesis_facts()["model_silo"], thesis_facts()["full_scale_silo"]
    t36 = load_table_3_6()
    rep.section(
        "Engineering model (Chapters 5-6): model silo, BDC1-3",
        f"The thesis chose B = {1000 * ms['kinematic_constant_m']:.1f} mm (twice the "
        f"{1000 * ms['particle_size_m']:.1f} mm pellets) and h_t = "
        f"{1000 * ms['top_layer_thickness_m']:.0f} mm by comparing figures (§6.3); here B and "
        "h_t are fitted by least squares (`analysis/models/kinematic_fit.py`) and the thesis's "
        "pair is scored by the same residual.",
    )
    kinematic_section(
        rep,
        "model_silo",
        "Model silo (BDC1-3)",
        bdc,
        geometry_of(bdc),
        thesis={"B_m": ms["kinematic_constant_m"], "top_layer_m": ms["top_layer_thickness_m"]},
        figs={
            "times": "6.4",
            "velocity": "6.7-6.8",
            "fcb": "6.9b",
            "paths": "6.10b",
            "sens": "6.11b-6.12b",
        },
        measured_fcb=(t36["z_m"], t36["concentric_m"]),
        sensitivity={"B_m": [0.0066, 0.0132], "top_layer_m": [0.05, 0.10]},
    )
    full = load_table_4_2()
    pcb = full.select(np.isfinite(full.residence_s))
    rep.section(
        "Engineering model (Chapters 5-6): full-scale Test PCB",
        "With the varying discharge rate Eq. (6.4) (`pcb_discharge_rate_m3_s`); level "
        "heights as assumed in `thesis_facts.toml`. Times in hours.",
    )
    kinematic_section(
        rep,
        "full_scale",
        "Test PCB",
        pcb,
        geometry_of(pcb),
        thesis={"B_m": fs["kinematic_constant_m"], "top_layer_m": fs["top_layer_thickness_m"]},
        rate=pcb_discharge_rate_m3_s,
        time_scale=3600.0,
        time_unit="hr",
        figs={
            "times": "6.3",
            "velocity": "6.6, 6.8",
            "fcb": "6.9a",
            "paths": "6.10a",
            "sens": "6.11a-6.12a",
        },
        sensitivity={"B_m": [0.0258, 0.0516], "top_layer_m": [0.5, 1.0]},
    )
    k = rep.numbers["kinematic"]
    rep.md += [
        f"R / B: {k['full_scale']['R_over_B']:.1f} (full scale) and "
        f"{k['model_silo']['R_over_B']:.1f} (model silo) with our fitted B; the thesis's "
        "40.7 and 49.2 are R / B for its chosen 51.6 and 6.6 mm (6.4.1).",
        "",
    ]


def run_thesis_report(out_dir: str | Path) -> Path:
    """Write ``report.md``, figures and ``report.json`` into ``out_dir``; returns report.md."""
    rep = Report(out_dir, "Thesis data: every analysis beside the thesis's numbers")
    rep.md += ["Sources, transcription choices and corrections: `docs/thesis_data.md`.", ""]
    bdc = load_table_3_3()
    _checks_section(rep, bdc)
    _model_silo_sections(rep, bdc)
    _full_scale_section(rep)
    _dilation_and_rates(rep)
    _engineering_model_sections(rep, bdc)
    B = rep.numbers["kinematic"]["model_silo"]["fits"]["B and h_t fitted"]["B_m"]
    inverse_section(rep, B_kinematic_m=B)
    return rep.write()
