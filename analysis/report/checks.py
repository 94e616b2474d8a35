"""The thesis report's transcription self-checks: each thesis summary table recomputed from our
transcription of its source table (:mod:`analysis.thesis.checks`), computed into one
:class:`TranscriptionChecks`, then rendered from it alone."""

from __future__ import annotations

from dataclasses import dataclass

from analysis.report.tools import Report, fmt
from analysis.thesis.checks import (
    CellCheck,
    FactCheck,
    compare_cells,
    pcb_volume_checks,
    recompute_table_4_3,
    recompute_table_8_1,
    table_3_2_from_3_1,
    table_5_2_from_5_1,
    table_8_1_as_cells,
)
from analysis.thesis.loaders import load_table_3_4, ring_statistics
from analysis.thesis.tables import load_table_4_2, load_table_4_3, load_table_8_1
from silo_io.residence_table import ResidenceTable


@dataclass(frozen=True)
class TranscriptionChecks:
    """Every self-check of the transcription.

    Attributes
    ----------
    table_3_4 : Table 3.4 (ring statistics) against our statistics of Table 3.3
    table_4_3 : Table 4.3 against our recomputation from Table 4.2 (averages [s], CoVs [%])
    table_4_3_bound : Table 4.3 cell -> the largest CoV change rounding Table 4.2 to 0.01 hr
        can make [percentage points]
    table_8_1 : Table 8.1 (mean residence time per ring [s]) against Table 3.3's
    derived : title -> (its cells, the display scale of its lengths): Table 3.2 from
        Table 3.1 [m, shown in mm], Table 5.2's k from Table 5.1 [-]
    pcb_volume : Test PCB's Eqs. (6.3)-(6.4) against the facts of the text
    """

    table_3_4: list[CellCheck]
    table_4_3: list[CellCheck]
    table_4_3_bound: dict
    table_8_1: list[CellCheck]
    derived: dict
    pcb_volume: list[FactCheck]


def compute_checks(bdc: ResidenceTable) -> TranscriptionChecks:
    """Every check of :class:`TranscriptionChecks`.

    Parameters
    ----------
    bdc : Table 3.3 (BDC1-3, :func:`~analysis.thesis.loaders.load_table_3_3`)

    Returns
    -------
    TranscriptionChecks
    """
    ours43, bound = recompute_table_4_3(load_table_4_2())
    return TranscriptionChecks(
        table_3_4=compare_cells(load_table_3_4(), ring_statistics(bdc, ddof=1)),
        table_4_3=compare_cells(load_table_4_3(), ours43),
        table_4_3_bound=bound,
        table_8_1=compare_cells(table_8_1_as_cells(load_table_8_1()), recompute_table_8_1(bdc)),
        derived={
            "Table 3.2 from Table 3.1": (compare_cells(*table_3_2_from_3_1()), 1000),
            "Table 5.2 (k) from Table 5.1": (compare_cells(*table_5_2_from_5_1()), 1),
        },
        pcb_volume=pcb_volume_checks(),
    )


def render_checks(rep: Report, c: TranscriptionChecks) -> None:
    """The self-checks section and its ``report.json`` entries, from ``c`` alone.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    c : the checks
    """
    rep.section(
        "Transcription self-checks",
        "Each thesis summary recomputed from our transcription of its source table; "
        "cells beyond 2 % are explained in `docs/thesis_data.md`.",
    )
    _render_3_4(rep, c.table_3_4)
    _render_4_3(rep, c.table_4_3, c.table_4_3_bound)
    _render_8_1(rep, c.table_8_1)
    _render_derived(rep, c.derived)
    _render_pcb_volume(rep, c.pcb_volume)


def _summary(title: str, rows: list[CellCheck], tail: str) -> list[str]:
    off = sum(not r.ok for r in rows)
    return [f"**{title}:** {len(rows) - off} of {len(rows)} cells within 2 %. {tail}", ""]


def _render_3_4(rep: Report, rows: list[CellCheck]) -> None:
    rep.numbers["table_3_4"] = [
        {
            "level": r.key[0],
            "statistic": r.key[1],
            "circle": r.key[2],
            "thesis": r.thesis,
            "ours": r.ours,
            "diff_pct": r.diff_pct,
        }
        for r in rows
    ]
    rep.md += _summary("Table 3.4 from Table 3.3", rows, "Cells differing by more:")
    rep.table(
        ["level", "statistic", "circle", "thesis", "ours", "difference"],
        [
            [r.key[0], r.key[1], r.key[2], f"{r.thesis:g}", fmt(r.ours, ".2f"), _pct(r)]
            for r in rows
            if not r.ok
        ],
    )


def _render_4_3(rep: Report, rows: list[CellCheck], bound: dict) -> None:
    rep.numbers["table_4_3"] = rows
    rep.md += _summary(
        "Table 4.3 from Table 4.2",
        rows,
        "The others, with the largest change rounding Table 4.2 to 0.01 hr can make:",
    )
    rep.table(
        ["level", "statistic", "ring", "thesis", "ours", "difference", "rounding bound [points]"],
        [
            [
                r.key[0],
                r.key[1],
                r.key[2],
                f"{r.thesis:g}",
                fmt(r.ours / (3600 if r.key[1] == "average" else 1), ".3f"),
                _pct(r),
                fmt(bound.get(r.key), ".2f"),
            ]
            for r in rows
            if not r.ok
        ],
    )


def _render_8_1(rep: Report, rows: list[CellCheck]) -> None:
    rep.numbers["table_8_1"] = rows
    rep.md += _summary(
        "Table 8.1 from Table 3.3",
        rows,
        "Cells differing by more (ring 0 = centre, ring k at r = 60 k mm):",
    )
    rep.table(
        ["level", "ring", "thesis [s]", "ours [s]", "difference"],
        [
            [r.key[0], r.key[1], f"{r.thesis:g}", fmt(r.ours, ".2f"), _pct(r)]
            for r in rows
            if not r.ok
        ],
    )


def _render_derived(rep: Report, derived: dict) -> None:
    for title, (rows, scale) in derived.items():
        rep.numbers[title] = rows
        rep.md += [f"**{title}:**", ""]
        rep.table(
            ["cell", "thesis", "ours", "difference"],
            [
                [
                    r.key,
                    fmt(r.thesis, ".3g", 1 if "cov" in str(r.key) else scale),
                    fmt(r.ours, ".3g", 1 if "cov" in str(r.key) else scale),
                    _pct(r),
                ]
                for r in rows
            ],
        )


def _render_pcb_volume(rep: Report, rows: list[FactCheck]) -> None:
    rep.numbers["pcb_volume_checks"] = rows
    rep.md += ["**Test PCB's remaining-volume polynomial Eq. (6.3) against the text:**", ""]
    rep.table(
        ["check", "text", "Eq. (6.3)/Eq. (6.4)", "difference"],
        [[r.what, fmt(r.thesis, ".2f"), fmt(r.ours, ".2f"), _pct(r)] for r in rows],
    )


def _pct(r: CellCheck | FactCheck) -> str:
    return fmt(r.diff_pct, "+.1f") + " %"
