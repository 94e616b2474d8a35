"""The coverage ledger (issue 14 item 4): every interval any validation stated, and how often it
held the truth, in one table and one figure of the combined scorecard (``docs/validation.md``).

A scenario's own scorecard covers the intervals its validation computed. The opt-in ones, the
posterior (``--posterior``), the fan's bootstrap (``--fan-bootstrap N``) and the measurement
model (``--timing-sd``, ``--lost``), are validations of their own, often on the same cached
runs in another output directory. The ledger reads every ``scorecard.json`` it is given and
keeps one row per (scenario, records, method, interval): where two scorecards state the same
one (the jump rule of a fan-bootstrap validation is the default validation's), the one over
the most runs wins, and of those the newest file, so a re-scored scenario replaces its older
rows and a two-run check does not replace a three-run validation.

Rows, from each card's ``aggregate``:

- the FCB rules (``fcb``) and the stream-tube fan (``inverse_fcb``) against the three truth
  definitions (displacement, relative speed, absolute speed), with the interval's mean width
  [particle diameters];
- the posterior's B(z) band against the simulator's B per field row, and its FCB band against
  the relative-speed truth (``posterior``);
- B's least-squares 95 % interval, engineering-model fit and centre-line method, against the
  simulator's B (from the runs' ``kinematic`` records, so older scorecards count too; the
  centre line's interval is recorded since 2026-12-17).

The ledger is cumulative: its rows are also kept in ``coverage_ledger.json`` beside its
figure (committed with the docs), and :func:`merge_stored` lays the scorecards found over
them by the same rule (a stored row gives way to a found one over at least as many runs). A
validation's output directory need not outlive its session: a later ``silo coverage`` on
other directories keeps the rows it does not restate.

An interval is called calibrated where its share is within
:data:`~analysis.report.validation.COVERAGE_TARGET` (``BAND`` here: the issue's 0.8-0.95,
the same band for the 95 % B intervals).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.report.tools import fmt, plt
from analysis.report.validation import COVERAGE_TARGET as BAND
from analysis.validation.ensemble import B_ESTIMATES, B_INTERVAL, estimate_coverage

#: The truth each column of the ledger scores against.
TRUTHS = ("displacement", "relative_speed", "absolute_speed", "B")
#: The markers that delimit the ledger in a markdown file (``silo coverage`` replaces between).
BEGIN, END = "<!-- coverage ledger: begin -->", "<!-- coverage ledger: end -->"


@dataclass(frozen=True)
class LedgerRow:
    """One stated interval of one scenario's validation and how often it held the truth.

    Attributes
    ----------
    scenario : the scenario's name
    regime_number : its mean regime number [-] (NaN: not measured)
    records : ``"perfect"`` or the measurement model (timing error, lost share)
    method, interval : the estimate and its interval's name
    covered : truth (one of :data:`TRUTHS`) -> (truth values inside, truth values scored)
    width_d : the interval's mean width [particle diameters] (NaN where not in d)
    runs : the runs the scorecard pooled
    source : the ``scorecard.json`` the row was read from
    half_width_d : the silo's axis-to-wall distance [particle diameters] (NaN: not known,
        as for rows stored before 2026-12-17): an interval at least this wide says little
        whatever its share
    """

    scenario: str
    regime_number: float
    records: str
    method: str
    interval: str
    covered: dict
    width_d: float
    runs: int
    source: str
    half_width_d: float = math.nan

    @property
    def wider_than_half_width(self) -> bool:
        """True when the interval's mean width is at least the half width (NaN: False)."""
        return bool(self.width_d >= self.half_width_d)

    def share(self, truth: str) -> float:
        """The share of the truth inside the interval [-] (NaN: not scored against it).

        Parameters
        ----------
        truth : one of :data:`TRUTHS`

        Returns
        -------
        float
        """
        c, n = self.covered.get(truth, (0, 0))
        return c / n if n else math.nan


def records_label(measurement: dict | None) -> str:
    """A validation's measurement model in words.

    Parameters
    ----------
    measurement : a scorecard's ``measurement`` (``timing_sd_s``, ``lost_fraction``)

    Returns
    -------
    str
        ``"perfect"`` for no timing error and no lost markers
    """
    m = measurement or {}
    sd, lost = m.get("timing_sd_s") or 0.0, m.get("lost_fraction") or 0.0
    if not sd and not lost:
        return "perfect"
    return f"timing {sd:g} s, {lost:.0%} lost"


def card_rows(card: dict, source: str = "") -> list[LedgerRow]:
    """The ledger's rows of one scorecard (module docstring).

    Parameters
    ----------
    card : a ``scorecard.json``'s content
    source : where it was read from

    Returns
    -------
    list of LedgerRow
    """
    a, runs = card.get("aggregate") or {}, len(card.get("runs") or [])
    rn = (card.get("regime_number") or {}).get("mean")
    base = dict(
        scenario=card.get("scenario", "?"),
        regime_number=math.nan if rn is None else float(rn),
        records=records_label(card.get("measurement")),
        runs=runs,
        source=source,
        half_width_d=_half_width_d(card),
    )
    methods = dict(a.get("fcb") or {})
    if a.get("inverse_fcb"):
        methods["stream-tube fan"] = a["inverse_fcb"]
    rows = []
    for method, defs in methods.items():
        by_interval: dict = {}
        for defn, st in defs.items():
            c = st.get("coverage") or {}
            if c.get("interval") and c.get("n"):
                width = (st.get("interval_width_d") or {}).get("mean")
                got = by_interval.setdefault(c["interval"], [{}, width])
                got[0][defn] = (int(c["covered"]), int(c["n"]))
        for interval, (covered, width) in by_interval.items():
            w = math.nan if width is None else float(width)
            rows.append(
                LedgerRow(method=method, interval=interval, covered=covered, width_d=w, **base)
            )
    post = a.get("posterior") or {}
    for key, method, truth in (
        ("fcb", "posterior FCB", "relative_speed"),
        ("B", "posterior B(z)", "B"),
    ):
        c = post.get(key) or {}
        if c.get("n"):
            rows.append(
                LedgerRow(
                    method=method,
                    interval=c.get("interval") or "posterior 90 %",
                    covered={truth: (int(c["covered"]), int(c["n"]))},
                    width_d=math.nan,
                    **base,
                )
            )
    return rows + _B_rows(card.get("runs") or [], base)


def _half_width_d(card: dict) -> float:
    """The silo's half width in particle diameters, from the card's first regime record (NaN
    when it has none)."""
    for r in card.get("regime") or []:
        hw, d = r.get("half_width_m"), r.get("diameter_m")
        if hw and d:
            return float(hw) / float(d)
    return math.nan


def _B_rows(runs: list, base: dict) -> list[LedgerRow]:
    """B's 95 % intervals against the simulator's B, from the runs' ``kinematic`` records."""
    kin = [r.get("kinematic") or {} for r in runs]
    rows = []
    for name, key in B_ESTIMATES:
        c = estimate_coverage(
            [k.get(f"B_{key}_m") for k in kin],
            [k.get(f"B_{key}_ci95_m") for k in kin],
            [k.get("B_truth_m") for k in kin],
            B_INTERVAL,
        )
        if c.n:
            rows.append(
                LedgerRow(
                    method=f"B, {name}",
                    interval=c.interval,
                    covered={"B": (c.covered, c.n)},
                    width_d=math.nan,
                    **base,
                )
            )
    return rows


def ledger(paths: list[Path]) -> list[LedgerRow]:
    """Every scorecard's rows, one per (scenario, records, method, interval): where several
    scorecards state the same interval, the one over the most runs, and of those the newest
    file (module docstring).

    Parameters
    ----------
    paths : ``scorecard.json`` files

    Returns
    -------
    list of LedgerRow
        sorted by scenario, records and method

    Raises
    ------
    ValueError
        naming a file that cannot be read or is not a scorecard (a half-written one is not
        skipped in silence)
    """
    found = []
    for p in {Path(p).resolve() for p in paths}:
        try:
            card = json.loads(p.read_text())
        except (OSError, ValueError) as exc:
            raise ValueError(f"{p}: expected a scorecard.json, could not read it ({exc})") from None
        if not isinstance(card, dict) or not isinstance(card.get("aggregate"), dict):
            raise ValueError(f"{p}: expected a scorecard.json with an 'aggregate' object")
        found.append((len(card.get("runs") or []), p.stat().st_mtime, str(p), card))
    rows: dict = {}
    for *_, src, card in sorted(found, reverse=True):  # most runs, then newest, keep their rows
        for r in card_rows(card, src):
            rows.setdefault(_key(r), r)
    return _in_order(rows.values())


def _key(r: LedgerRow) -> tuple:
    """What makes two rows the same stated interval."""
    return (r.scenario, r.records, r.method, r.interval)


def _in_order(rows) -> list[LedgerRow]:
    """By scenario, perfect records first, then method."""
    return sorted(rows, key=lambda r: (r.scenario, r.records != "perfect", r.records, r.method))


def merge_stored(stored: list[LedgerRow], found: list[LedgerRow]) -> list[LedgerRow]:
    """The stored ledger with the rows just read laid over it: a found row replaces the stored
    one of its (scenario, records, method, interval) when it pools at least as many runs
    (module docstring); stored rows nothing restates stay.

    Parameters
    ----------
    stored : :func:`read_stored`
    found : :func:`ledger` of the scorecards given

    Returns
    -------
    list of LedgerRow
        sorted as :func:`ledger` sorts
    """
    rows = {_key(r): r for r in stored}
    for r in found:
        if _key(r) not in rows or r.runs >= rows[_key(r)].runs:
            rows[_key(r)] = r
    return _in_order(rows.values())


def stored_json(rows: list[LedgerRow]) -> str:
    """The ledger's rows as the JSON :func:`read_stored` reads back (NaN as null).

    Parameters
    ----------
    rows : the ledger

    Returns
    -------
    str
    """

    def num(v):
        return None if v is None or not math.isfinite(v) else float(v)

    out = [
        {
            "scenario": r.scenario,
            "regime_number": num(r.regime_number),
            "records": r.records,
            "method": r.method,
            "interval": r.interval,
            "covered": {t: [int(c), int(n)] for t, (c, n) in r.covered.items()},
            "width_d": num(r.width_d),
            "runs": int(r.runs),
            "source": r.source,
            "half_width_d": num(r.half_width_d),
        }
        for r in rows
    ]
    return json.dumps({"ledger_rows": out}, indent=1) + "\n"


def read_stored(path: Path) -> list[LedgerRow]:
    """The rows a ledger stored (:func:`stored_json`); none when there is no file.

    Parameters
    ----------
    path : the ``coverage_ledger.json``

    Returns
    -------
    list of LedgerRow

    Raises
    ------
    ValueError
        naming the file when it is not a stored ledger (a damaged store is not replaced in
        silence: its rows would be lost)
    """
    if not Path(path).exists():
        return []
    try:
        items = json.loads(Path(path).read_text())["ledger_rows"]
        return [
            LedgerRow(
                scenario=str(d["scenario"]),
                regime_number=math.nan if d["regime_number"] is None else d["regime_number"],
                records=str(d["records"]),
                method=str(d["method"]),
                interval=str(d["interval"]),
                covered={t: (int(c), int(n)) for t, (c, n) in d["covered"].items()},
                width_d=math.nan if d["width_d"] is None else d["width_d"],
                runs=int(d["runs"]),
                source=str(d["source"]),
                half_width_d=math.nan if d.get("half_width_d") is None else d["half_width_d"],
            )
            for d in items
        ]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(
            f"{path}: expected the stored coverage ledger ({{'ledger_rows': [...]}}), "
            f"could not read it ({exc!r}); mend or remove it (silo coverage --fresh)"
        ) from None


def _cell(row: LedgerRow, truth: str) -> str:
    c, n = row.covered.get(truth, (0, 0))
    return f"{c / n:.2f} ({c}/{n})" if n else "-"


def calibrated_against(row: LedgerRow) -> str:
    """The truths whose share lies in :data:`BAND`, in words.

    Parameters
    ----------
    row : a ledger row

    Returns
    -------
    str
        ``"none"`` when no scored truth does; a calibrated interval at least the half width
        wide says so (the share stays the measure, as in the scenario's own verdict)
    """
    ok = [t.replace("_", " ") for t in TRUTHS if BAND[0] <= row.share(t) <= BAND[1]]
    if not ok:
        return "none"
    return ", ".join(ok) + ("; wider than the half width" if row.wider_than_half_width else "")


def render_ledger(rows: list[LedgerRow], figure_link: str | None = None) -> list[str]:
    """The ledger as a markdown section between :data:`BEGIN` and :data:`END`.

    Parameters
    ----------
    rows : :func:`ledger`
    figure_link : the figure's link from the markdown (None: no figure)

    Returns
    -------
    list of str
    """
    lines = [
        BEGIN,
        "## Coverage ledger: every stated interval against the truth",
        "",
        "Every interval the validations state (the default ones, the posterior, the fan's "
        "bootstrap, the measurement model's runs), the share of the truth inside it pooled "
        "over levels, sides and repeats (B: over runs; B(z): over field rows), and its mean "
        f"width. Calibrated: a share within {BAND[0]}-{BAND[1]}. Regenerate this section "
        "with `silo coverage DIR ... --docs docs/validation.md`; the rows come from each "
        "directory's `scorecard.json` (`analysis/report/coverage.py`).",
        "",
        "At a glance, perfect records (each cell the share against the displacement / "
        "relative-speed / absolute-speed truth, or against B; bold: calibrated against one "
        "of them; scenarios by regime number):",
        "",
        *render_matrix(rows),
        "Every row, with the counts and the measurement model's runs:",
        "",
        "| scenario (regime) | records | method | interval | displacement | relative speed | "
        "absolute speed | B | width [d] | runs | calibrated against |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.scenario} ({fmt(r.regime_number, '.2f')}) | {r.records} | {r.method} | "
            f"{r.interval} | "
            + " | ".join(_cell(r, t) for t in TRUTHS)
            + f" | {fmt(r.width_d, '.1f')} | {r.runs} | {calibrated_against(r)} |"
        )
    if figure_link:
        lines += ["", f"![coverage ledger, perfect records]({figure_link})"]
    return lines + ["", END]


def render_matrix(rows: list[LedgerRow], records: str = "perfect") -> list[str]:
    """The ledger at a glance: one line per method and interval, one column per scenario
    (by regime number), each cell the shares against the truths scored (displacement /
    relative speed / absolute speed for an FCB; B for the B intervals), bold where any lies
    in :data:`BAND`, marked † where the interval is at least the half width wide.

    Parameters
    ----------
    rows : :func:`ledger`
    records : the measurement model shown

    Returns
    -------
    list of str
        a markdown table and a blank line (empty when no row has these records)
    """
    rows = [r for r in rows if r.records == records]
    if not rows:
        return []
    cols = _columns(rows)
    keys = sorted({(r.method, r.interval) for r in rows})
    at = {(r.method, r.interval, r.scenario): r for r in rows}
    out = [
        "| method | interval | " + " | ".join(cols) + " |",
        "|---|---|" + "---|" * len(cols),
    ]
    for m, iv in keys:
        cells = []
        for c in cols:
            r = at.get((m, iv, c))
            if r is None:
                cells.append("")
                continue
            txt = " / ".join(fmt(r.share(t), ".2f") for t in TRUTHS if t in r.covered)
            txt = f"**{txt}**" if calibrated_against(r) != "none" else txt
            cells.append(txt + (" †" if r.wider_than_half_width else ""))
        out.append(f"| {m} | {iv} | " + " | ".join(cells) + " |")
    if any(r.wider_than_half_width for r in rows):
        out += [
            "",
            "†: the interval's mean width is at least the silo's half width (rows kept from "
            "ledgers stored before the half width was recorded are not compared).",
        ]
    return out + [""]


def _columns(rows: list[LedgerRow]) -> list[str]:
    """The rows' scenarios by regime number (unmeasured last), then name."""
    rn = {r.scenario: r.regime_number for r in rows}
    return sorted(rn, key=lambda s: (rn[s] if math.isfinite(rn[s]) else 9.0, s))


def ledger_figure(rows: list[LedgerRow], png: Path) -> Path:
    """One heat map per truth: each interval's share by scenario (perfect records; scenarios
    by regime number), the calibrated band in white, too narrow red, too wide blue.

    Parameters
    ----------
    rows : :func:`ledger`
    png : the figure to write

    Returns
    -------
    pathlib.Path
        ``png``
    """
    from matplotlib.colors import TwoSlopeNorm

    perfect = [r for r in rows if r.records == "perfect"]
    cols = _columns(perfect)
    fig, axes = plt.subplots(2, 2, figsize=(12, 6 + 0.8 * len(cols)))
    axes = axes.ravel()
    norm = TwoSlopeNorm(vmin=0.0, vcenter=sum(BAND) / 2, vmax=1.0)
    for ax, truth in zip(axes, TRUTHS):
        labels = sorted({f"{r.method}: {r.interval}" for r in perfect if truth in r.covered})
        ax.set_title(f"truth: {truth.replace('_', ' ')}", fontsize=9)
        if not labels:
            ax.axis("off")
            ax.text(0.5, 0.5, "no interval scored", ha="center", transform=ax.transAxes)
            continue
        grid = np.full((len(labels), len(cols)), np.nan)
        for r in perfect:
            key = f"{r.method}: {r.interval}"
            if truth in r.covered and key in labels:
                grid[labels.index(key), cols.index(r.scenario)] = r.share(truth)
        ax.imshow(np.ma.masked_invalid(grid).T, cmap="RdBu", norm=norm, aspect="auto")
        for (i, j), v in np.ndenumerate(grid):
            if math.isfinite(v):
                ax.text(i, j, f"{v:.2f}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(labels)), labels, rotation=60, ha="right", fontsize=7)
        ax.set_yticks(range(len(cols)), cols, fontsize=7)
    fig.suptitle(
        f"share of the truth inside each interval (calibrated: {BAND[0]}-{BAND[1]})", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return png


def ledger_section(rows: list[LedgerRow], png: Path, doc: Path) -> list[str]:
    """The ledger's markdown section and figure for a document.

    Parameters
    ----------
    rows : :func:`ledger`
    png : where the figure goes
    doc : the markdown file the section is for (the figure is linked relative to it)

    Returns
    -------
    list of str
        empty when there are no rows
    """
    if not rows:
        return []
    png.parent.mkdir(parents=True, exist_ok=True)
    ledger_figure(rows, png)
    return render_ledger(rows, os.path.relpath(png, doc.parent))


def replace_section(text: str, section: list[str], before: str = "## Validation scorecard:") -> str:
    """A markdown text with its ledger section (between :data:`BEGIN` and :data:`END`) replaced,
    or, if it has none, inserted before the first line starting with ``before`` (at the end
    when there is no such line).

    Parameters
    ----------
    text : the markdown
    section : :func:`render_ledger`'s lines
    before : where a new section goes

    Returns
    -------
    str
    """
    lines = text.splitlines()
    if BEGIN in lines and END in lines[lines.index(BEGIN) :]:
        i = lines.index(BEGIN)
        j = i + lines[i:].index(END)
        lines[i : j + 1] = section
    else:
        at = next((k for k, ln in enumerate(lines) if ln.startswith(before)), len(lines))
        lines[at:at] = section + [""]
    return "\n".join(lines) + "\n"
