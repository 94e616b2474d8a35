"""The thesis report's full-scale section (Chapter 4, Test PCB): the FCB methods on the
detected markers of Table 4.2, and the thesis's own reading of them (§4.5.2.3), computed into
one :class:`FullScaleSection`, then rendered from it alone."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.report.residence import DatasetFcb, compute_dataset, render_dataset
from analysis.report.tools import Report, fmt
from analysis.thesis.tables import load_table_4_2, thesis_facts
from silo_io.residence_table import ResidenceTable

#: The thesis figures each of the section's figures imitates.
FIGURES = {"radial": "4.9", "height": "4.9", "zones": "4.11", "cov": "4.10", "fcb": "4.11"}


@dataclass(frozen=True)
class RingJump:
    """The largest difference between adjacent rings' mean residence times at one level
    (§4.5.2.3): ``level``, the ``rings`` ``(inner, outer)``, the thesis's ``thesis_s`` and our
    ``ours_s`` from Table 4.2 [s]."""

    level: int
    rings: tuple
    thesis_s: float
    ours_s: float


@dataclass(frozen=True)
class FullScaleSection:
    """Everything the full-scale section shows.

    Attributes
    ----------
    table : the detected markers of Table 4.2 (an undetected one may have left unseen, §4.4)
    total_time_s : the whole discharge, 3.5 hr [s]
    dataset : the FCB methods on it (:class:`~analysis.report.residence.DatasetFcb`)
    jumps : the thesis's largest adjacent-ring jumps beside ours (:class:`RingJump` each)
    jump_rule_levels : the levels where the jump rule (a third of the discharge) answers
    cov_peaks_m : the CoV peak's radius at each level [m]
    thesis_cov_peak_m, thesis_cov_peak_levels : the thesis's CoV peak [m] and its levels
    """

    table: ResidenceTable
    total_time_s: float
    dataset: DatasetFcb
    jumps: list[RingJump]
    jump_rule_levels: list[int]
    cov_peaks_m: np.ndarray
    thesis_cov_peak_m: float
    thesis_cov_peak_levels: list[int]


def ring_mean_s(table: ResidenceTable, level: int, ring: int) -> float:
    """The mean residence time of a level's ring over its detected markers.

    Parameters
    ----------
    table : the markers
    level, ring : the level and ring numbers

    Returns
    -------
    float
        [s]; NaN when no marker of the ring was detected
    """
    m = (table.level == level) & (table.ring == ring) & np.isfinite(table.residence_s)
    return float(table.residence_s[m].mean()) if m.any() else math.nan


def compute_full_scale() -> FullScaleSection:
    """The full-scale section's numbers, Test PCB.

    Returns
    -------
    FullScaleSection
    """
    f = thesis_facts()["full_scale_silo"]
    full = load_table_4_2()
    pcb = full.select(np.isfinite(full.residence_s))
    dataset = compute_dataset(pcb, f["discharge_time_s"])
    jumps = [
        RingJump(lv, (a, b), t, ring_mean_s(pcb, lv, b) - ring_mean_s(pcb, lv, a))
        for lv, (a, b), t in zip(
            f["largest_jump_levels"], f["largest_jump_rings"], f["largest_jump_s"]
        )
    ]
    levels = [int(v) for v in np.unique(pcb.level)]
    no_answer = dataset.columns["jump rule"].no_answer
    return FullScaleSection(
        table=pcb,
        total_time_s=f["discharge_time_s"],
        dataset=dataset,
        jumps=jumps,
        jump_rule_levels=[lv for lv in levels if lv not in no_answer],
        cov_peaks_m=np.asarray(dataset.methods["CoV peak"].peak_m["radial"], float),
        thesis_cov_peak_m=f["cov_peak_radius_m"],
        thesis_cov_peak_levels=list(f["cov_peak_levels"]),
    )


def render_full_scale(rep: Report, s: FullScaleSection) -> None:
    """The full-scale section and its ``report.json`` entries, from ``s`` alone.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    s : the result
    """
    hr = 3600.0
    rep.section(
        "Full-scale test PCB (Chapter 4)",
        "Level heights: Levels 3 and 5 from the text (2.60, 4.84 m), the others "
        f"assumed (`thesis_facts.toml`). Times in hours. Only the {len(s.table)} detected "
        "markers are used: an undetected one may have left unseen §4.4, so it is not counted "
        "as having stayed.",
    )
    render_dataset(
        rep,
        "PCB",
        "Test PCB",
        s.table,
        s.total_time_s,
        s.dataset,
        FIGURES,
        unit=1.0,
        unit_name="m",
        time_scale=hr,
        time_unit="hr",
    )
    rep.numbers.setdefault("datasets", {})["PCB"] = s.dataset.to_dict()
    rep.md += ["Largest difference between adjacent rings' mean times (4.5.2.3):", ""]
    rep.table(
        ["level", "rings", "thesis [hr]", "ours [hr]", "difference"],
        [
            [
                j.level,
                f"{j.rings[0]}-{j.rings[1]}",
                f"{j.thesis_s / hr:g}",
                fmt(j.ours_s / hr, ".2f"),
                fmt(100 * (j.ours_s - j.thesis_s) / j.thesis_s, "+.1f") + " %",
            ]
            for j in s.jumps
        ],
    )
    rep.numbers["pcb_jumps"] = [
        {"level": j.level, "rings": j.rings, "thesis_hr": j.thesis_s / hr, "ours_hr": j.ours_s / hr}
        for j in s.jumps
    ]
    rep.numbers["pcb_cov_peaks_m"] = s.cov_peaks_m
    levels = [int(v) for v in np.unique(s.table.level)]
    lo, hi = min(s.thesis_cov_peak_levels), max(s.thesis_cov_peak_levels)
    unclear = [lv for lv in levels if lv > hi]
    rep.md += [
        f"Jump rule (one third of {s.total_time_s / hr:.1f} hr): FCB between rings "
        f"at levels {s.jump_rule_levels} (the thesis reads levels "
        f"{min(j.level for j in s.jumps)}-{max(j.level for j in s.jumps)} only, by the largest "
        f"difference). CoV peaks (thesis: r = {s.thesis_cov_peak_m:.3f} m at levels {lo}-{hi}"
        + (f", no clear peak at {', '.join(map(str, unclear))}" if unclear else "")
        + "): ours at "
        + ", ".join(f"level {lv}: {p:.3f} m" for lv, p in zip(levels, s.cov_peaks_m)),
        "",
    ]
