"""The combined scorecard of the shipped scenarios (``docs/validation.md``), from each
scenario's ``scorecard.md`` that :mod:`silo.validation` writes:

- :func:`write_docs` : the whole file from every scenario's scorecard (``silo validate --all
  --docs FILE``), a kept scenario's last scorecard dated;
- :func:`update_docs` : one scenario's section and table rows replaced in an existing file
  (``silo validate NAME --docs FILE``), every other line left as it was;
- :func:`check_docs` : what that replacement would change, written nowhere (``silo validate
  NAME --docs FILE --check``): whether the file still says what the code gives;
- :func:`ledger_part` : the coverage ledger, cumulative over the rows stored beside the file
  (``silo coverage``, and :func:`write_docs`).

Both write the file whole or not at all (:func:`silo.outdir.write_whole`); the markdown tables
are :mod:`analysis.report.combined`'s.
"""

from __future__ import annotations

import difflib
import json
import time
from pathlib import Path


def write_docs(
    reports: list[Path],
    path: Path,
    failed: list | None = None,
    excluded: list | None = None,
    kept: list | None = None,
) -> Path:
    """The combined scorecard of several scenarios (``docs/validation.md``): each scenario's
    markdown, its figures linked relative to ``path``.

    Parameters
    ----------
    reports : each scenario's ``scorecard.md``
    path : the combined file
    failed : (scenario, why) of validations that failed
    excluded : scenarios left out with no scorecard
    kept : scorecards of scenarios left out of this run, included as their own last validation
        wrote them (dated, so a stale one shows)

    Returns
    -------
    pathlib.Path
        ``path``
    """
    import os.path

    from .outdir import write_whole

    figdir = path.parent / "validation"
    parts = [
        "# Validation scorecard of the shipped scenarios",
        "",
        "Regenerate with `make validation` (`silo validate --all --docs docs/validation.md`). "
        "Each section is one scenario's `scorecard.md`.",
        "",
    ]
    for name in excluded or []:
        parts += [
            f"**{name}: left out of this run** (`--exclude`); its scorecard comes from "
            f"`silo validate {name} --repeats 2`.",
            "",
        ]
    for name, why in failed or []:
        parts += [f"**{name}: the validation failed** ({why}).", ""]
    kept = [Path(k) for k in kept or []]
    from analysis.report.combined import headline_table, regime_map

    parts += headline_table([Path(r) for r in list(reports) + kept])
    figdir.mkdir(parents=True, exist_ok=True)
    parts += regime_map(
        [Path(r) for r in list(reports) + kept],
        figdir / "regime_map.png",
        os.path.relpath(figdir / "regime_map.png", path.parent),
    )
    # the ledger of these scorecards over the stored one; `silo coverage` adds the opt-in
    # validations' rows
    cards = [Path(r).with_suffix(".json") for r in list(reports) + kept]
    cards = [c for c in cards if c.exists()]  # a scorecard.md alone states no coverage
    parts += ledger_part(cards, path)[1] + [""]
    for rep in list(reports) + kept:
        parts += _scenario_section(Path(rep), rep in kept, figdir, path) + [""]
    return write_whole(path, "\n".join(parts) + "\n")


def ledger_store(doc: Path) -> Path:
    """Where the coverage ledger of a combined scorecard keeps its rows.

    Parameters
    ----------
    doc : the markdown file (``docs/validation.md``)

    Returns
    -------
    pathlib.Path
        ``validation/coverage_ledger.json`` beside it, next to the ledger's figure
    """
    return doc.parent / "validation" / "coverage_ledger.json"


def ledger_part(cards: list[Path], doc: Path, fresh: bool = False) -> tuple[list, list[str]]:
    """The coverage ledger of a combined scorecard: the rows of ``cards`` laid over the ledger
    stored beside ``doc`` (``validation/coverage_ledger.json``, which is rewritten with the
    result: :func:`analysis.report.coverage.merge_stored`), and the section with its figure.

    Parameters
    ----------
    cards : ``scorecard.json`` files
    doc : the markdown file the section is for
    fresh : ignore the stored rows (the ledger of ``cards`` alone)

    Returns
    -------
    rows : the ledger's rows
    section : its markdown lines (empty without rows)

    Raises
    ------
    ValueError
        naming a scorecard or the store when one cannot be read
    """
    from analysis.report.coverage import (
        ledger,
        ledger_section,
        merge_stored,
        read_stored,
        stored_json,
    )
    from silo.outdir import write_whole

    store = ledger_store(doc)
    rows = merge_stored([] if fresh else read_stored(store), ledger(cards))
    if rows:
        store.parent.mkdir(parents=True, exist_ok=True)
        write_whole(store, stored_json(rows))
    return rows, ledger_section(rows, store.with_suffix(".png"), doc)


def update_docs(report: Path, path: Path) -> Path:
    """One scenario's part of an existing combined scorecard (``docs/validation.md``) replaced
    by its new ``scorecard.md``: its section, its headline and regime-map rows (added where it
    had none), the regime map's figure drawn again from the table; every other scenario's
    section, the header and the coverage ledger are left as they were (``silo coverage``
    rewrites the ledger). For a validation of one scenario, which :func:`write_docs` cannot
    combine without every other scenario's scorecard.

    Parameters
    ----------
    report : the scenario's ``scorecard.md`` (its ``scorecard.json`` beside it)
    path : the combined file

    Returns
    -------
    pathlib.Path
        ``path``
    """
    import os.path

    from analysis.report import combined

    from .outdir import write_whole

    _, lines = _spliced(report, path, copy_figures=True)
    png = path.parent / "validation" / "regime_map.png"
    if f"![regime map]({os.path.relpath(png, path.parent)})" in lines:
        combined.regime_map_figure(combined.regime_points(lines), png)
    return write_whole(path, "\n".join(lines).rstrip("\n") + "\n")


def check_docs(report: Path, path: Path) -> list[str]:
    """What :func:`update_docs` would change in ``path``, as a unified diff, with nothing
    written or copied: empty when the combined scorecard already says, line for line, what
    this validation says (its section, headline row and regime-map row). The timing line
    (:data:`analysis.report.validation.TIMING_LINE`) is left out of the comparison: it is the
    machine's, not the scores'. A note added to the section by hand shows as a removed line,
    since an update would drop it.

    Parameters
    ----------
    report : the scenario's ``scorecard.md`` (its ``scorecard.json`` beside it)
    path : the combined file

    Returns
    -------
    list of str
        the diff's lines (``---``/``+++`` header, ``@@`` hunks; ``-`` the file's, ``+`` the
        validation's)
    """
    from analysis.report.validation import TIMING_LINE

    def scores(lines: list[str]) -> list[str]:
        return [x for x in lines if not x.startswith(TIMING_LINE)]

    old, new = _spliced(report, path, copy_figures=False)
    # compare what the files would hold: update_docs ends the file at its last line
    old, new = ("\n".join(x).rstrip("\n").splitlines() for x in (old, new))
    diff = difflib.unified_diff(
        scores(old), scores(new), fromfile=str(path), tofile=str(report), lineterm="", n=0
    )
    return list(diff)


def _spliced(report: Path, path: Path, copy_figures: bool) -> tuple[list[str], list[str]]:
    """The lines of ``path`` as they are, and with ``report``'s scenario spliced in
    (:func:`update_docs`); the file is read once."""
    from analysis.report import combined

    if not path.exists():
        raise FileNotFoundError(
            f"{path}: no combined scorecard to update (write one with "
            f"`silo validate --all --docs {path}`)"
        )
    name = json.loads(report.with_suffix(".json").read_text())["scenario"]
    figdir = path.parent / "validation"
    head = [r for r in combined.headline_table([report]) if combined.line_name(r) == name]
    regime = combined.regime_rows([report])[0]
    lines = path.read_text().splitlines()
    return lines, combined.splice_scenario(
        lines,
        name,
        _scenario_section(report, False, figdir, path, copy_figures),
        head[0] if head else None,
        regime[0] if regime else None,
    )


def _scenario_section(
    rep: Path, kept: bool, figdir: Path, doc: Path, copy_figures: bool = True
) -> list[str]:
    """One scenario's ``scorecard.md`` for the combined file: headings one level down, its
    figures copied beside the docs (the run directories are not versioned; not with
    ``copy_figures`` False) and linked from ``doc``; a kept one (left out of this run) says
    when its own validation wrote it."""
    import os.path
    import shutil

    from analysis.report.combined import KEPT_NOTE

    text = rep.read_text().splitlines()
    if kept:
        when = time.strftime("%Y-%m-%d %H:%M", time.gmtime(rep.stat().st_mtime))
        note = (
            f"{KEPT_NOTE} (`--exclude`): this is the scorecard "
            f"its own validation wrote on {when} UTC (`silo validate {rep.parent.name}`).*"
        )
        text = text[:1] + ["", note] + text[1:]
    dest = figdir / rep.parent.name
    if copy_figures:
        dest.mkdir(parents=True, exist_ok=True)
        for png in rep.parent.glob("*.png"):
            shutil.copy2(png, dest / png.name)
    rel = os.path.relpath(dest, doc.parent)
    out = []
    for line in text:
        if line.startswith("# ") or line.startswith("## "):
            line = "#" + line
        out.append(line.replace("](", f"]({rel}/") if "![" in line else line)
    return out
