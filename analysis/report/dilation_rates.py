"""The thesis report's dilation (Table 3.8, §3.9) and discharge-rate (§3.8) sections, computed
into one :class:`DilationAndRates`, then rendered from it alone."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.methods import discharge_rate as dr
from analysis.methods.dilation import dilation, flowing_bulk_density
from analysis.report.tools import Report, fmt
from analysis.thesis.loaders import read_data_file
from analysis.thesis.tables import thesis_facts


@dataclass(frozen=True)
class DilationRow:
    """One row of Table 3.8: time ``t_s`` [s], the printed dilation ``thesis_pct`` and ours
    from its volumes by Eq. (3.11), ``ours_pct`` [%]."""

    t_s: float
    thesis_pct: float
    ours_pct: float


@dataclass(frozen=True)
class RatePrediction:
    """A discharge correlation's rate for the model silo's semicircular outlet
    ``predicted_m3_s`` [m^3/s] and its difference from the measured rate ``diff_pct`` [%]."""

    predicted_m3_s: float
    diff_pct: float


@dataclass(frozen=True)
class DilationAndRates:
    """Everything the two sections show.

    Attributes
    ----------
    dilation : Table 3.8's rows recomputed (:class:`DilationRow` each)
    bulk_density_kg_m3 : the bulk density at rest (Table 3.2) [kg/m^3]
    flowing_density_kg_m3 : the flowing bulk density from our mean dilation [kg/m^3]
    thesis_flowing_density_kg_m3 : the thesis's (§3.9) [kg/m^3]
    rates : correlation (with its equation) -> :class:`RatePrediction`
    measured_m3_s : the measured concentric discharge rate (§3.8) [m^3/s]
    particle_size_m : the size the correlations use, the pellet thickness [m]
    """

    dilation: list[DilationRow]
    bulk_density_kg_m3: float
    flowing_density_kg_m3: float
    thesis_flowing_density_kg_m3: float
    rates: dict
    measured_m3_s: float
    particle_size_m: float


def compute_dilation_and_rates() -> DilationAndRates:
    """The dilation and discharge-rate numbers of the model silo.

    Returns
    -------
    DilationAndRates
    """
    f = thesis_facts()["model_silo"]
    _, d_rows, _ = read_data_file("table_3_8_dilation.csv")
    rows = [
        DilationRow(
            float(r["time_s"]),
            float(r["dilation_pct"]),
            100 * dilation(float(r["q_exit_cm3"]), float(r["q_cone_cm3"]), float(r["q_flow_cm3"])),
        )
        for r in d_rows
    ]
    D, x, beta = f["outlet_diameter_m"], f["particle_size_m"], f["angle_of_repose_deg"]
    rs = f["particle_density_kg_m3"]
    rb = f["correlation_bulk_over_particle_density"] * rs
    circular = {
        "Deming-Mehring Eq. (3.1)": dr.deming_mehring(D, x, rb, beta),
        "Fowler-Glastonbury Eq. (3.3)": dr.fowler_glastonbury(D, x, rb),
        "Beverloo Eq. (3.4)": dr.beverloo(D, x, rb),
        "Brown-Richards Eq. (3.5)": dr.brown_richards(D, x, rs),
        "Harmens Eq. (3.6)": dr.harmens(D, x, rs, beta),
        "Al-Din-Gunn Eq. (3.7), pi/4 for D/4": dr.al_din_gunn(D, x, rb) * math.pi / D,
    }
    q = f["discharge_rate_concentric_m3_s"]
    rates = {}
    for name, W in circular.items():
        Q = dr.semicircle_volume_rate(W, rb)
        rates[name] = RatePrediction(Q, 100 * (Q - q) / q)
    return DilationAndRates(
        dilation=rows,
        bulk_density_kg_m3=f["bulk_density_kg_m3"],
        flowing_density_kg_m3=flowing_bulk_density(
            f["bulk_density_kg_m3"], np.mean([r.ours_pct for r in rows]) / 100
        ),
        thesis_flowing_density_kg_m3=f["flowing_bulk_density_kg_m3"],
        rates=rates,
        measured_m3_s=q,
        particle_size_m=x,
    )


def render_dilation_and_rates(rep: Report, c: DilationAndRates) -> None:
    """Both sections, their figures and ``report.json`` entries, from ``c`` alone.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    c : the result
    """
    rep.section("Dilation (Table 3.8, 3.9)")
    rep.table(
        ["t [s]", "thesis [%]", "ours [%]", "difference [points]"],
        [
            [r.t_s, r.thesis_pct, fmt(r.ours_pct), fmt(r.ours_pct - r.thesis_pct, "+.1f")]
            for r in c.dilation
        ],
    )
    rep.md += [
        f"Flowing bulk density from the mean dilation: {c.flowing_density_kg_m3:.1f} kg/m^3 "
        f"(thesis {c.thesis_flowing_density_kg_m3:.1f}).",
        "",
    ]
    rep.numbers["dilation"] = c.dilation
    with rep.figure(
        "dilation.png", "Dilation of the flowing solid against time (cf. Fig. 3.47)", size=(6, 4)
    ) as (fig, ax):
        t = [r.t_s for r in c.dilation]
        ax.plot(t, [r.thesis_pct for r in c.dilation], "ks-", label="Table 3.8")
        ax.plot(t, [r.ours_pct for r in c.dilation], "o--", label="ours Eq. (3.11)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("dilation psi [%]")
        ax.set_ylim(0, 25)
        ax.legend()
    _render_rates(rep, c)


def _render_rates(rep: Report, c: DilationAndRates) -> None:
    measured = f"{c.measured_m3_s:.2e}".replace("e-0", "e-")
    rep.section(
        f"Discharge rate (§3.8): predicted against the measured {measured} m^3/s",
        "Semicircular outlet: 80 % of half the circular-outlet rate (the thesis's rule); "
        f"x = {1000 * c.particle_size_m:.1f} mm.",
    )
    rep.numbers["discharge"] = c.rates
    rep.table(
        ["correlation", "predicted [m^3/s]", "difference"],
        [
            [n, f"{v.predicted_m3_s:.3e}", fmt(v.diff_pct, "+.1f") + " %"]
            for n, v in c.rates.items()
        ],
    )
    with rep.figure(
        "discharge_rates.png", "Measured and predicted discharge rates (cf. Fig. 3.46)", size=(7, 4)
    ) as (fig, ax):
        ax.barh(list(c.rates), [1e4 * v.predicted_m3_s for v in c.rates.values()])
        ax.axvline(1e4 * c.measured_m3_s, color="k", ls="--", label=f"measured {measured} m^3/s")
        ax.set_xlabel("volumetric discharge rate [1e-4 m^3/s]")
        ax.legend(fontsize=8)
