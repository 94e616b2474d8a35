"""The thesis's tables checked against each other, cell by cell (issue 3, SPEC section 3).

Each ``recompute_*`` function rebuilds a summary table of the thesis from our transcription of
its source table; :func:`compare_cells` lists the cells that differ by more than a relative
tolerance. The differing cells and their explanations are in ``docs/thesis_data.md``; the
tests assert the lists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.thesis.tables import (
    load_table_3_1,
    load_table_3_2,
    load_table_5_1,
    load_table_5_2,
    pcb_discharge_rate_m3_s,
    pcb_remaining_volume_m3,
    thesis_facts,
)
from silo_io.residence_table import ResidenceTable


@dataclass(frozen=True)
class CellCheck:
    """One printed cell of a thesis table against our recomputation.

    Attributes
    ----------
    key : the cell (the table's own key: e.g. ``(level, statistic, circle)``)
    thesis : the printed value, in the table's unit
    ours : the recomputed value, same unit (NaN where we cannot recompute it)
    diff_pct : ``100 (ours - thesis) / thesis`` [%]
    ok : whether within the comparison's relative tolerance
    """

    key: object
    thesis: float
    ours: float
    diff_pct: float
    ok: bool


def compare_cells(printed: dict, ours: dict, rtol: float = 0.02) -> list[CellCheck]:
    """Every printed cell of a thesis table against our recomputation.

    Parameters
    ----------
    printed : cell key -> the printed value
    ours : cell key -> our value, same unit (a missing key: not recomputed)
    rtol : the relative tolerance a cell is ``ok`` within [-]

    Returns
    -------
    list of CellCheck
        sorted by key; a cell we cannot recompute has ``ours`` NaN
    """
    rows = []
    for key, v in sorted(printed.items()):
        o = ours.get(key, math.nan)
        d = 100 * (o - v) / v if v != 0 and math.isfinite(o) else math.nan
        rows.append(CellCheck(key, v, o, d, math.isfinite(d) and abs(d) <= 100 * rtol))
    return rows


def cov_rounding_bound_pct(values: np.ndarray, step: float) -> float:
    """The largest change of a sample CoV that rounding every value to ``step`` can cause: the
    centred rounding errors have norm <= ``sqrt(n) step / 2``, so the sample standard deviation
    moves by at most ``step/2 sqrt(n / (n - 1))``.

    Parameters
    ----------
    values : the values (as printed, rounded)
    step : the rounding step, in the values' unit

    Returns
    -------
    float
        [percentage points]
    """
    n = len(values)
    return 100 * step / 2 * math.sqrt(n / (n - 1)) / float(np.mean(values))


def recompute_table_4_3(table: ResidenceTable) -> tuple[dict, dict]:
    """Table 4.3 from Table 4.2: averages also for single markers, CoVs (sample, n - 1) from two
    markers up. Table 4.2 prints hours to 0.01 hr.

    Parameters
    ----------
    table : Table 4.2 (:func:`~analysis.thesis.tables.load_table_4_2`)

    Returns
    -------
    cells : dict
        ``(level, "average" | "cov", ring)`` -> average [s] or CoV [%]
    bounds : dict
        the same keys -> the largest CoV change the hour rounding can make [points]
    """
    out, bound = {}, {}
    for lv in np.unique(table.level):
        for ring in np.unique(table.ring):
            m = (table.level == lv) & (table.ring == ring) & np.isfinite(table.residence_s)
            v = table.residence_s[m]
            if len(v) == 0:
                continue
            out[(int(lv), "average", int(ring))] = float(v.mean())
            if len(v) >= 2:
                key = (int(lv), "cov", int(ring))
                out[key] = 100 * float(np.std(v, ddof=1) / v.mean())
                bound[key] = cov_rounding_bound_pct(v, 36.0)
    return out, bound


def recompute_table_8_1(table: ResidenceTable) -> dict[tuple[int, int], float]:
    """Table 8.1 from Table 3.3, pooled over the tests, the centre tracer as ring 0 (blanks
    skipped).

    Parameters
    ----------
    table : Table 3.3 (:func:`~analysis.thesis.loaders.load_table_3_3`)

    Returns
    -------
    dict
        ``(level, ring)`` -> mean residence time [s]
    """
    out = {}
    for lv in np.unique(table.level):
        for ring in range(6):
            m = (table.level == lv) & (table.ring == ring) & np.isfinite(table.residence_s)
            if m.any():
                out[(int(lv), ring)] = float(table.residence_s[m].mean())
    return out


def table_8_1_as_cells(t81: dict) -> dict[tuple[int, int], float]:
    """Table 8.1 as cells (ring = r / 60 mm).

    Parameters
    ----------
    t81 : :func:`~analysis.thesis.tables.load_table_8_1`

    Returns
    -------
    dict
        ``(level, ring)`` -> the printed mean residence time [s]
    """
    out = {}
    for i, z in enumerate(t81["z_m"]):
        for j, r in enumerate(t81["r_m"]):
            v = t81["residence_s"][i, j]
            if math.isfinite(v):
                out[(int(round(z / 0.1)), int(round(r / 0.06)))] = float(v)
    return out


def table_3_2_from_3_1() -> tuple[dict, dict]:
    """Table 3.2's size statistics recomputed from Table 3.1 (sample CoV).

    Returns
    -------
    printed, ours : dict
        ``diameter_max`` ... ``thickness_cov`` -> value [m, %]
    """
    t31, t32 = load_table_3_1(), load_table_3_2()
    ours = {}
    for q in ("diameter", "thickness"):
        v = t31[q]
        ours.update(
            {
                f"{q}_max": v.max(),
                f"{q}_min": v.min(),
                f"{q}_mean": v.mean(),
                f"{q}_cov": 100 * np.std(v, ddof=1) / v.mean(),
            }
        )
    return {k: t32[k] for k in ours}, ours


def table_5_2_from_5_1() -> tuple[dict, dict]:
    """k = B / x_mean from Table 5.1's B and Table 5.2's sizes.

    Returns
    -------
    printed, ours : dict
        material -> k [-]
    """
    t51, t52 = load_table_5_1(), load_table_5_2()
    B = dict(zip(t51["material"], t51["B"]))
    printed = dict(zip(t52["material"], t52["k"]))
    return printed, {m: B[m] / x for m, x in zip(t52["material"], t52["x_mean"])}


@dataclass(frozen=True)
class FactCheck:
    """A fact the thesis's text states (``what``, its value ``thesis``) against the value of
    an equation (``ours``, same unit), and ``diff_pct`` = ``100 (ours - thesis) / thesis`` [%]."""

    what: str
    thesis: float
    ours: float
    diff_pct: float


def pcb_volume_checks() -> list[FactCheck]:
    """Eqs. (6.3)-(6.4) against the facts the text states about Test PCB's discharge.

    Returns
    -------
    list of FactCheck
    """
    f = thesis_facts()["full_scale_silo"]
    rows = [
        (
            "initial volume pi R^2 H [m^3] vs Eq. (6.3) at t = 0",
            math.pi * f["radius_m"] ** 2 * f["fill_height_m"],
            float(pcb_remaining_volume_m3(0.0)),
        ),
        (
            "remaining at the end, 3.5 hr [m^3] (§6.2.1.1) vs Eq. (6.3)",
            f["remaining_volume_end_m3"],
            float(pcb_remaining_volume_m3(f["discharge_time_s"])),
        ),
        (
            "rate in the first 2.5 hr, about 12 m^3/hr (§4.5.1) vs Eq. (6.4) at 2.5 hr",
            12.0,
            float(pcb_discharge_rate_m3_s(2.5 * 3600) * 3600),
        ),
        (
            "rate in the last hour, about 40 m^3/hr (§4.5.1) vs Eq. (6.4) at 3.0 hr",
            40.0,
            float(pcb_discharge_rate_m3_s(3.0 * 3600) * 3600),
        ),
    ]
    return [FactCheck(w, a, b, 100 * (b - a) / a) for w, a, b in rows]
