"""`silo thesis`'s sections on the thesis's own terms: what Table 3.6 traced (which truth
definition its fitted field reproduces), the thesis on the regime map by each definition, and
the thesis beside the DEM scenarios by what the residence times show
(:mod:`analysis.thesis.regime`, :mod:`analysis.thesis.observables`). The closure test is
:mod:`analysis.report.closure`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.report.tools import Report, fmt
from analysis.thesis.regime import (
    B_CANDIDATES_M,
    mean_downward_speed_m_s,
    thesis_regime_numbers,
    traced_fit,
)
from analysis.validation.regime import (
    THESIS_FCB_RADIUS_M,
    THESIS_REGIME_NUMBER,
)
from silo_io.fcb_definitions import TRACED_EQUIVALENT, FcbDefinition

#: The definitions the thesis is placed by: the scorecard's three and the traced-equivalent.
MAP_DEFINITIONS = (
    FcbDefinition("relative_speed", 0.01),
    FcbDefinition("relative_speed", 0.05),
    FcbDefinition("absolute_speed", 1.0),
    TRACED_EQUIVALENT,
)
_KINDS = ("relative_speed", "mean_speed")


def _mm(v) -> str:
    return " / ".join(fmt(x, ".0f", 1000) for x in np.atleast_1d(v))


def traced_section(rep: Report) -> dict:
    """Which threshold's contour in the fitted field reproduces Table 3.6, per kind and B.

    Parameters
    ----------
    rep : the report

    Returns
    -------
    dict
        the numbers (``report.json``'s ``traced_fit``)
    """
    rep.section(
        "What Table 3.6 traced: the truth definition it matches",
        "Table 3.6 is the boundary of moving solid traced by eye through the front wall "
        "during stoppages (§3.4.2, §3.5.4). Through the thesis's fitted kinematic field (half "
        "cylinder, Eq. (5.6), q = 4.97e-4 m^3/s), the threshold of each kind whose contour "
        "fits Table 3.6 best (least RMS over z = 100-500 mm, and over 200-500 mm): a share of "
        "the axis speed, or a share of the mean downward speed "
        f"({1000 * mean_downward_speed_m_s():.2f} mm/s), a fixed speed.",
    )
    rows, numbers = [], []
    for B in B_CANDIDATES_M:
        for kind in _KINDS:
            for z_min in (0.0, 0.2):
                f = traced_fit(kind, B, z_min)
                numbers.append(
                    {
                        "B_m": B,
                        "kind": kind,
                        "z_min_m": z_min,
                        "value": f.value,
                        "speed_mm_per_s": f.speed_mm_per_s,
                        "rms_m": f.rms_m,
                        "contour_m": f.contour_m,
                    }
                )
                rows.append(
                    [
                        fmt(B, ".2f", 1000),
                        kind.replace("_", " "),
                        f"{z_min * 1000:.0f}",
                        f"{f.value:.3g}",
                        fmt(f.speed_mm_per_s, ".2f"),
                        fmt(f.rms_m, ".1f", 1000),
                        _mm(f.contour_m),
                    ]
                )
    rep.table(
        [
            "B [mm]",
            "kind",
            "from z [mm]",
            "best threshold",
            "as a speed [mm/s]",
            "RMS [mm]",
            f"contour at z = 100-500 mm [mm] (Table 3.6: {_mm(THESIS_FCB_RADIUS_M)})",
        ],
        rows,
    )
    rep.md += [
        f"The scorecard's traced-equivalent truth is `{TRACED_EQUIVALENT.name}` "
        f"({TRACED_EQUIVALENT.label}).",
        "",
    ]
    return {"fits": numbers, "traced_equivalent": TRACED_EQUIVALENT.name}


def map_section(rep: Report, B_samples_m=None) -> dict:
    """The thesis's regime number (half-width over R at 300 mm) by each definition, per B, and
    over the B posterior's draws when given.

    Parameters
    ----------
    rep : the report
    B_samples_m : draws of the constant-B posterior [m] (None: the interval is not given)

    Returns
    -------
    dict
        the numbers (``report.json``'s ``regime_map``)
    """
    rep.section(
        "The thesis on the regime map, by the scorecard's definitions",
        "The regime number is the FCB half-width over the axis-to-wall distance at the middle "
        "standard height (300 of 870 mm), by the truth definition named; here through the "
        "thesis's fitted field, as every DEM scenario's is through its measured one. "
        "B = 6.6 mm (§6.3), 7.03 mm (the engineering model fitted here), 8.4 mm (the pooled "
        "centre line).",
    )
    by_B = thesis_regime_numbers(MAP_DEFINITIONS, B_CANDIDATES_M)
    interval = {}
    if B_samples_m is not None and len(B_samples_m):
        qB = np.quantile(np.asarray(B_samples_m, float), [0.05, 0.5, 0.95])
        interval = {k: v.tolist() for k, v in thesis_regime_numbers(MAP_DEFINITIONS, qB).items()}
    rows = []
    for d in MAP_DEFINITIONS:
        iv = interval.get(d.name)
        rows.append(
            [
                d.label,
                " / ".join(f"{v:.2f}" for v in by_B[d.name]),
                f"{iv[1]:.2f} [{iv[0]:.2f}, {iv[2]:.2f}]" if iv else "-",
            ]
        )
    rep.table(["definition", "B = 6.6 / 7.03 / 8.4 mm", "B posterior: median [90 %]"], rows)
    rep.md += [
        f"The calibration's regime-number target is {THESIS_REGIME_NUMBER} (1 %, B = 7.03 mm). "
        "Table 3.6 itself gives 167.6 / 325 = 0.52 at 300 mm.",
        "",
    ]
    return {
        "by_B": {k: v.tolist() for k, v in by_B.items()},
        "B_m": B_CANDIDATES_M,
        "posterior_quantiles": interval,
    }


def observables_section(rep: Report, bdc, total_time_s: float, scorecard_dirs) -> dict:
    """The thesis beside each concentric DEM scenario by the observables of
    :mod:`analysis.thesis.observables` (level means), and the scenarios nearest it.

    Parameters
    ----------
    rep : the report
    bdc : Table 3.3 (BDC1-3)
    total_time_s : BDC's total discharge time [s]
    scorecard_dirs : validation output folders of concentric scenarios (BDC is concentric;
        :func:`analysis.report.closure.outlet_of` tells them), their
        ``experiments/*/residence_times.csv`` read

    Returns
    -------
    dict
        scenario -> {"distance", "observables"}
    """
    from analysis.thesis.observables import LEVELS, distances, observables
    from silo_io.residence_table import ResidenceTable, read_table

    thesis = observables(bdc, total_time_s)
    scen = {}
    for d in scorecard_dirs or ():
        tabs = [read_table(p) for p in sorted(Path(d).glob("experiments/*/residence_times.csv"))]
        if not tabs:
            continue
        # the repeats pooled, as the thesis pooled BDC1-3, at their mean discharge time
        T = float(
            np.mean([t.experiment.discharge_time_s or np.nanmax(t.residence_s) for t in tabs])
        )
        scen[Path(d).name] = observables(ResidenceTable.concat(tabs), T)
    if not scen:
        return {}
    dist = distances(thesis, scen)
    kinds = ("fcb/jump rule", "fcb/inverted V", "fcb/CoV peak", "core_share", "spread", "centre_T")

    def row(name, o):
        cells = [" / ".join(fmt(o.get(f"{k}@{lv}"), ".2f") for lv in LEVELS) for k in kinds]
        return [name, fmt(dist.get(name), ".2f") if name in dist else "-"] + cells

    rep.section(
        "The thesis and the scenarios by what the residence times show",
        "Observables computed the same way from BDC1-3 and from each concentric scenario's "
        "synthetic experiments (`analysis/thesis/observables.py`), per level 1-5: each "
        "method's FCB over the axis-to-wall distance, the inverted V's core share (rings "
        "weighted alike), the rings' mean CoV, the centre marker's time over the discharge "
        "time; the distance is the RMS difference, each observable scaled by its spread over "
        "the scenarios. Nearest first.",
    )
    rows = [row("thesis BDC1-3", thesis)] + [row(n, scen[n]) for n in sorted(scen, key=dist.get)]
    rep.table(["", "distance"] + [k.replace("fcb/", "FCB / R, ") for k in kinds], rows)
    return {n: {"distance": dist[n], "observables": scen[n]} for n in scen} | {"thesis": thesis}
