"""``silo thesis``: every analysis of this package on the thesis's own data, each number beside
the thesis's, written as ``report.md`` + PNG figures + ``report.json`` (every number).

Sections: the transcription self-checks (Tables 3.2, 3.4, 4.3, 5.2, 8.1, Eq. (6.3)); the three FCB
methods on the concentric (BDC1-3), fully eccentric (BDE1-2), half eccentric (BDH1-2) and
full-scale (PCB) data; dilation (Table 3.8); discharge-rate correlations (§3.8); the engineering
model of chapters 5-6 fitted to the model silo and to Test PCB; the inverse analysis of chapters
7-8 on Table 8.1, by the thesis's single paths and by stream tubes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.core.geometry import geometry_of
from analysis.report.checks import compute_checks, render_checks
from analysis.report.closure import closure_section, load_scorecards
from analysis.report.dilation_rates import compute_dilation_and_rates, render_dilation_and_rates
from analysis.report.full_scale import compute_full_scale, render_full_scale
from analysis.report.inverse import inverse_section
from analysis.report.kinematic import kinematic_section
from analysis.report.residence import dataset_section
from analysis.report.thesis_regime import map_section, traced_section
from analysis.report.tools import Report
from analysis.thesis.loaders import (
    front_wall_position,
    load_table_3_3,
    load_table_3_5,
    load_table_3_6,
    load_table_3_7,
)
from analysis.thesis.tables import (
    load_table_4_2,
    pcb_discharge_rate_m3_s,
    thesis_facts,
)

#: Mean total discharge time of BDC1-3 (244, 249, 243 s, Table 3.3 caption), and 3.5.3's 246 s.
BDC_TOTAL_TIME_S = 246.0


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
        f"{fs['radius_m'] / fs['kinematic_constant_m']:.1f} and "
        f"{ms['radius_m'] / ms['kinematic_constant_m']:.1f} are R / B for its chosen "
        f"{1000 * fs['kinematic_constant_m']:.1f} and {1000 * ms['kinematic_constant_m']:.1f} "
        "mm (6.4.1).",
        "",
    ]


def run_thesis_report(
    out_dir: str | Path, posterior: bool = False, closure_dirs=(), progress: bool | str = False
) -> Path:
    """Write ``report.md``, figures and ``report.json`` into ``out_dir``.

    Parameters
    ----------
    out_dir : the output folder
    posterior : also the regime number's interval over the constant-B posterior of BDC1-3
        (sampled once, cached in ``out_dir/posterior``)
    closure_dirs : validation output folders (``scorecard.json``) of the DEM scenarios around
        the thesis, for the closure test (none: no closure section)
    progress : the posterior's progress (as
        :func:`~analysis.models.posterior.sample_kinematic_posterior`)

    Returns
    -------
    pathlib.Path
        ``report.md``
    """
    load_scorecards(closure_dirs)  # a bad folder is named before the work starts
    rep = Report(out_dir, "Thesis data: every analysis beside the thesis's numbers")
    rep.md += ["Sources, transcription choices and corrections: `docs/thesis_data.md`.", ""]
    bdc = load_table_3_3()
    render_checks(rep, compute_checks(bdc))
    _model_silo_sections(rep, bdc)
    render_full_scale(rep, compute_full_scale())
    render_dilation_and_rates(rep, compute_dilation_and_rates())
    _engineering_model_sections(rep, bdc)
    B = rep.numbers["kinematic"]["model_silo"]["fits"]["B and h_t fitted"]["B_m"]
    inverse_section(rep, B_kinematic_m=B)
    rep.numbers["traced_fit"] = traced_section(rep)
    rep.numbers["regime_map"] = map_section(rep, _B_draws(out_dir, progress) if posterior else None)
    rep.numbers["closure"] = closure_section(rep, bdc, BDC_TOTAL_TIME_S, closure_dirs)
    return rep.write()


def _B_draws(out_dir, progress) -> np.ndarray:
    """The constant-B posterior's draws of B for BDC1-3 [m] (cached with the posterior report's
    chains)."""
    from analysis.report.posterior import compute_posteriors, thesis_cases

    case = [c for c in thesis_cases() if c.key == "model_silo"]
    return compute_posteriors(Path(out_dir) / "posterior", case, progress)["model_silo"].values(
        "B0_m"
    )
