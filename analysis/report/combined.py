"""The combined scorecard of several scenarios (``docs/validation.md``): the headline table,
the regime map and the discharge-rate ratios, read from each scenario's ``scorecard.json``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from analysis.report.tools import fmt, mean_sd, plt

#: The heading that opens a scenario's section of the combined scorecard.
SECTION = "## Validation scorecard: "
#: The headings of the two tables one row a scenario, written and spliced here.
HEADLINE, REGIME = "## Headline numbers", "## Regime map"
#: How a kept section's note begins (:func:`silo.validation_docs.write_docs` writes it).
KEPT_NOTE = "*Left out of the last `make validation`"
#: The FCB rules of the headline and regime-map tables, in their column order.
_METHODS = ("jump rule", "inverted V", "CoV peak")


def degenerate_note(k: int, runs: int) -> str:
    """The note on degenerate stream-tube fans.

    Parameters
    ----------
    k : the runs whose fan is degenerate
    runs : the runs

    Returns
    -------
    str
        empty when none is
    """
    return f" ({k} of {runs} fans degenerate, a tube squeezed to zero width)" if k else ""


def headline_table(reports: list[Path]) -> list[str]:
    """Markdown lines for the combined scorecard (``docs/validation.md``): one row per scenario
    of the headline scores, read from the ``scorecard.json`` beside each ``scorecard.md``
    (mean ± sd over the repeats).

    Parameters
    ----------
    reports : each scenario's ``scorecard.md``

    Returns
    -------
    list of str
    """
    rows = []
    for rep in reports:
        js = rep.with_suffix(".json")
        if not js.exists():
            continue
        card = json.loads(js.read_text())
        a = card["aggregate"]
        fcb = {m: a["fcb"].get(m, {}).get("displacement", {}) for m in _METHODS}
        jump = mean_sd(fcb["jump rule"].get("rms_d"), ".1f")
        answered = (fcb["jump rule"].get("answered") or {}).get("mean")
        if answered is not None and math.isfinite(answered):
            jump = "no answer" if jump == "-" else jump + f" ({answered:.0%})"
        fan = (a.get("inverse_fcb") or {}).get("displacement", {}).get("rms_d")
        B = " / ".join(
            mean_sd(a.get(k), ".1f", 1000) for k in ("B_fit_m", "B_centre_line_m", "B_truth_m")
        )
        core = mean_sd(a.get("inverse_speed_rel_rms_core"), ".2f") + degenerate_note(
            a.get("inverse_degenerate_runs") or 0, len(card.get("runs", []))
        )
        rn = mean_sd(card.get("regime_number"), ".2f")
        rows.append(
            f"| {card['scenario']} | {rn} | {jump} | {mean_sd(fcb['inverted V'].get('rms_d'), '.1f')} | "
            f"{mean_sd(fcb['CoV peak'].get('rms_d'), '.1f')} | {mean_sd(fan, '.1f')} | {B} | "
            f"{mean_sd(a.get('dilation_error'), '+.3f')} | {mean_sd(a.get('rms_share'), '.0f', 100)} | "
            f"{core} |"
        )
    if not rows:
        return []
    return [
        HEADLINE,
        "",
        "FCB: RMS error over the levels against the displacement truth [particle diameters] "
        "(jump rule: the share of levels it answers); the stream-tube fan's edges likewise. "
        "B [mm]: engineering-model fit / centre-line method / measured in the simulated flow. "
        "Dilation: inferred minus true. Model RMS: the engineering model's residence-time "
        "RMS as a share of the discharge time [%]. Core speeds: the stream tubes' central "
        "half against the true profile (RMS / peak). Means ± sd over the repeats; each "
        "scenario's section below has every truth definition and the adaptive seeding.",
        "",
        "Regime number: the channel's half-width (1 % of the axis speed) over the "
        "axis-to-wall distance at the middle standard height, 0.345 of the fill (the "
        "thesis's silo: 0.59-0.67 by the same definition through its fitted field, "
        "`docs/thesis_data.md`; 1: the channel fills the silo).",
        "",
        "| scenario | regime number | jump rule [d] | inverted V [d] | CoV peak [d] | "
        "fan edge [d] | B fit / centre / measured [mm] | dilation error | model RMS [%] | "
        "core speeds |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
    ]


def regime_rows(reports: list[Path]) -> tuple[list[str], dict]:
    """The regime map's table rows, ordered by regime number, and the figure's points.

    Parameters
    ----------
    reports : each scenario's ``scorecard.md`` (its ``scorecard.json`` is read)

    Returns
    -------
    rows : list of str
        one markdown row a scenario with a measured regime number
    pts : dict
        method -> [(regime number, RMS [d], RMS [half widths]), ...]
    """
    rows, pts = [], {}
    for rep in reports:
        js = rep.with_suffix(".json")
        if not js.exists():
            continue
        card = json.loads(js.read_text())
        rn = (card.get("regime_number") or {}).get("mean")
        if rn is None or not math.isfinite(rn):
            continue
        a = card["aggregate"]
        cells = []
        for m in _METHODS:
            st = a["fcb"].get(m, {}).get("displacement", {})
            d_, hw = (
                (st.get("rms_d") or {}).get("mean"),
                (st.get("rms_half_width") or {}).get("mean"),
            )
            pts.setdefault(m, []).append((rn, d_, hw))
            cells.append(f"{fmt(d_, '.1f')} / {fmt(hw, '.2f')}")
        fan = ((a.get("inverse_fcb") or {}).get("displacement", {}).get("rms_d") or {}).get("mean")
        pts.setdefault("fan edge", []).append((rn, fan, math.nan))
        cells.append(fmt(fan, ".1f"))
        rows.append((rn, f"| {card['scenario']} | {rn:.2f} | " + " | ".join(cells) + " |"))
    return [r for _, r in sorted(rows)], pts


def regime_map(reports: list[Path], png: Path, link: str) -> list[str]:
    """The regime map of the combined scorecard: each FCB method's RMS error (displacement truth),
    in particle diameters and in half widths, against the scenario's regime number.

    Parameters
    ----------
    reports : each scenario's ``scorecard.md``
    png : the figure to write
    link : the figure's link from the markdown

    Returns
    -------
    list of str
        a table and the figure's link
    """
    rows, pts = regime_rows(reports)
    if not rows:
        return []
    ratios = rate_ratios(reports)
    regime_map_figure(pts, png)
    return [
        REGIME,
        "",
        "Each FCB method's RMS error against the displacement truth (particle diameters / "
        "half widths) by the scenario's regime number (the channel's half-width over the "
        "axis-to-wall distance at 0.345 of the fill, 1 %-speed truth; mean over the "
        "repeats): the thesis's internal funnel flow is at 0.59-0.67 by the same definition "
        "(through its fitted field; Table 3.6's traced boundary gives 0.52, a narrower "
        "definition), 1 a channel that fills the silo.",
        "",
        "| scenario | regime number | jump rule | inverted V | CoV peak | fan edge [d] |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
        *ratios,
        f"![regime map]({link})",
        "",
    ]


def regime_map_figure(pts: dict, png: Path) -> Path:
    """The regime map's figure.

    Parameters
    ----------
    pts : method -> [(regime number, RMS [d], RMS [half widths]), ...] (NaN where a method
        has none)
    png : the figure to write

    Returns
    -------
    pathlib.Path
        ``png``
    """
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for k, (m, p) in enumerate(pts.items()):
        p = sorted((x for x in p if x[1] is not None and math.isfinite(x[1])), key=lambda x: x[0])
        if not p:
            continue
        axes[0].plot([x[0] for x in p], [x[1] for x in p], "o-", color=f"C{k}", label=m)
        hw = [(x[0], x[2]) for x in p if x[2] is not None and math.isfinite(x[2])]
        if hw:
            axes[1].plot(*zip(*hw), "o-", color=f"C{k}", label=m)
    for ax, lab in zip(axes, ("FCB RMS error [d]", "FCB RMS error [half width]")):
        ax.axvspan(0.4, 0.65, color="k", alpha=0.08)
        ax.set_xlabel("regime number: channel / half width at mid height")
        ax.set_ylabel(lab)
    axes[0].legend(fontsize=8)
    axes[0].set_title("grey: the thesis's silo (Table 3.6: 0.52 at 300 mm)", fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return png


def rate_ratios(reports: list[Path]) -> list[str]:
    """Each ``<x>-eccentric`` / ``<x>-concentric`` pair's discharge-rate ratio (mean of the runs'
    steady bulk rates) beside the thesis's 1.07 (§3.10).

    Parameters
    ----------
    reports : each scenario's ``scorecard.md``

    Returns
    -------
    list of str
    """
    from analysis.validation.regime import THESIS_RATE_RATIO_ECC_CONC

    rates = {}
    for rep in reports:
        js = rep.with_suffix(".json")
        if js.exists():
            card = json.loads(js.read_text())
            r = [x["rate_m2_per_s"] for x in card.get("regime", []) if x.get("rate_m2_per_s")]
            if r:
                rates[card["scenario"]] = (float(np.mean(r)), len(r))
    out = []
    for name, (ecc, n) in sorted(rates.items()):
        if name.endswith("-eccentric") and not name.endswith("half-eccentric"):
            conc = rates.get(name[: -len("eccentric")] + "concentric")
            if conc:
                out.append(
                    f"Discharge-rate ratio {name} / {name[: -len('eccentric')]}concentric: "
                    f"{ecc / conc[0]:.2f} ({n} and {conc[1]} runs; the thesis's "
                    f"model silo: {THESIS_RATE_RATIO_ECC_CONC:.2f}, §3.10)."
                )
    return out + ([""] if out else [])


def splice_scenario(
    lines: list[str], name: str, section: list[str], headline: str | None, regime: str | None
) -> list[str]:
    """The combined scorecard's lines with one scenario's section, headline row and regime-map
    row replaced, or added where it had none (a section before the kept ones, the headline
    row last, the regime row in regime-number order); every other line is left as it was.

    Parameters
    ----------
    lines : the combined scorecard's lines
    name : the scenario
    section : its section's lines (from its heading on)
    headline, regime : its rows of the two tables (None: leave that table alone)

    Returns
    -------
    list of str
    """
    heads = [i for i, line in enumerate(lines) if line.startswith(SECTION)]
    mine = [i for i in heads if line_name(lines[i]) == name]
    if mine:
        start = mine[0]
        end = next((i for i in heads if i > start), len(lines))
    else:
        kept = [i for i in heads if _is_kept(lines[i : i + 4])]
        start = end = kept[0] if kept else len(lines)
    lines = lines[:start] + section + [""] + lines[end:]
    if headline:
        lines = _splice_row(lines, HEADLINE, name, headline, ordered=False)
    if regime:
        lines = _splice_row(lines, REGIME, name, regime, ordered=True)
    return lines


def line_name(line: str) -> str:
    """The scenario a section heading or a table row names.

    Parameters
    ----------
    line : ``## Validation scorecard: NAME`` or ``| NAME | ...``

    Returns
    -------
    str
    """
    if line.startswith(SECTION):  # a hand-added "(kept, DATE)" after the name is not part of it
        return (line[len(SECTION) :].split() or [""])[0]
    return line.strip("|").split("|")[0].strip()


def _is_kept(head: list[str]) -> bool:
    """Whether a section (its first lines) is a kept one: a scorecard left out of the last
    combined validation (:func:`silo.validation_docs.write_docs`'s note, or a heading marked so)."""
    return "(kept" in head[0] or any(KEPT_NOTE in x for x in head)


def _splice_row(lines: list[str], heading: str, name: str, row: str, ordered: bool) -> list[str]:
    """``row`` in place of the table row naming ``name`` under ``heading`` (or added: last, or
    by the second cell's number with ``ordered``)."""
    top, end = _table_span(lines, heading)
    rows = lines[top:end]
    at = [k for k, r in enumerate(rows) if line_name(r) == name]
    if at:
        rows[at[0]] = row
    elif ordered:
        rows.append(row)
        rows.sort(key=lambda r: float(r.strip("|").split("|")[1]))
    else:
        rows.append(row)
    return lines[:top] + rows + lines[end:]


def _table_span(lines: list[str], heading: str) -> tuple[int, int]:
    """The first and one-past-the-last line of the rows of the table under ``heading``."""
    if heading not in lines:
        raise ValueError(f"combined scorecard: no '{heading}' table")
    i = lines.index(heading)
    top = next(k for k in range(i, len(lines)) if lines[k].startswith("|---")) + 1
    end = next((k for k in range(top, len(lines)) if not lines[k].startswith("|")), len(lines))
    return top, end


def regime_points(lines: list[str]) -> dict:
    """The regime map's points read back from its table in the combined scorecard (so the
    figure can be drawn again when one scenario's row changes).

    Parameters
    ----------
    lines : the combined scorecard's lines

    Returns
    -------
    dict
        method -> [(regime number, RMS [d], RMS [half widths]), ...], as :func:`regime_rows`
    """

    def num(cell: str) -> float:
        cell = cell.strip()
        return math.nan if cell in ("", "-") else float(cell)

    top, end = _table_span(lines, REGIME)
    pts: dict = {}
    for row in lines[top:end]:
        cells = row.strip("|").split("|")
        rn = num(cells[1])
        for m, cell in zip(_METHODS, cells[2:5]):
            d_, hw = cell.split("/")
            pts.setdefault(m, []).append((rn, num(d_), num(hw)))
        pts.setdefault("fan edge", []).append((rn, num(cells[5]), math.nan))
    return pts
