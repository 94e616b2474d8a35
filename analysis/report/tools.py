"""A markdown + PNG + JSON report under construction (the one stateful helper of the reports).

``Report`` collects markdown lines and a JSON tree of every number, and writes figures next to
the markdown; the science lives in the analysis modules, which never import this.
"""

from __future__ import annotations

import json
import math
from contextlib import contextmanager
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis.validation.ensemble import Stats  # noqa: E402
from silo_io.mcap_contract import jsonable  # noqa: E402


def fmt(value, spec: str = ".1f", scale: float = 1.0) -> str:
    """A number formatted, ``-`` for None/NaN.

    Parameters
    ----------
    value : the number
    spec : the format spec
    scale : what ``value`` is multiplied by first (a unit change)

    Returns
    -------
    str
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value * scale, spec)


def level_grid(n: int) -> tuple[int, int]:
    """The layout of a small-multiples figure with one panel per level, at most 4 across.

    Parameters
    ----------
    n : panels

    Returns
    -------
    columns, rows : int
    """
    ncols = min(4, n)
    return ncols, math.ceil(n / ncols)


def finish_level_grid(
    fig, axes, n_used: int, xlabel: str, ylabel: str, legend_size: int = 7
) -> None:
    """Hide the unused panels, put the legend on the first, label the whole figure.

    Parameters
    ----------
    fig, axes : the figure and its (rows, columns) axes
    n_used : panels drawn
    xlabel, ylabel : the figure's labels
    legend_size : the legend's font size
    """
    for ax in axes.flat[n_used:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=legend_size)
    fig.supxlabel(xlabel)
    fig.supylabel(ylabel)


class Report:
    """Markdown lines ``md``, numbers ``numbers`` (a dict tree), figures in ``out``."""

    def __init__(self, out_dir: str | Path, title: str):
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        self.md: list[str] = [f"# {title}", ""]
        self.numbers: dict = {}

    def section(self, title: str, *text: str) -> None:
        """Start a section.

        Parameters
        ----------
        title : its heading
        *text : paragraphs under it
        """
        self.md += ["", f"## {title}", ""] + list(text) + ([""] if text else [])

    def table(self, header: list[str], rows: list[list]) -> None:
        """A markdown table.

        Parameters
        ----------
        header : the column names
        rows : the rows, one value a cell (shown with ``str``)
        """
        self.md += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        self.md += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
        self.md.append("")

    @contextmanager
    def figure(self, name: str, caption: str, size=(7, 5), ncols: int = 1, nrows: int = 1, **kw):
        """``with report.figure("x.png", "caption") as (fig, ax): ...`` saves and links it.

        Parameters
        ----------
        name : the PNG's file name in the report's folder
        caption : its caption
        size : (width, height) [in]
        ncols, nrows : the axes grid
        **kw : ``matplotlib.pyplot.subplots``' keywords

        Yields
        ------
        fig, ax : the figure and its axes
        """
        fig, ax = plt.subplots(nrows, ncols, figsize=size, squeeze=(ncols * nrows == 1), **kw)
        try:
            yield fig, ax
            fig.tight_layout()
            fig.savefig(self.out / name, dpi=100)
        finally:
            plt.close(fig)
        self.md += [f"![{caption}]({name})", "", f"*{caption}*", ""]

    def write(self, stem: str = "report") -> Path:
        """Write ``<stem>.md`` and ``<stem>.json`` (:attr:`numbers`, NaN as null).

        Parameters
        ----------
        stem : the files' name

        Returns
        -------
        pathlib.Path
            the markdown file
        """
        (self.out / f"{stem}.json").write_text(json.dumps(jsonable(self.numbers), indent=1) + "\n")
        path = self.out / f"{stem}.md"
        path.write_text("\n".join(self.md) + "\n")
        return path


def mean_sd(st: Stats | dict | None, spec: str = ".2f", scale: float = 1.0) -> str:
    """``mean ± sd`` of a :class:`~analysis.validation.ensemble.Stats`, or of its scorecard
    JSON.

    Parameters
    ----------
    st : the statistics (None: none)
    spec : the format of both numbers (a ``+`` is dropped for the sd)
    scale : what they are multiplied by first (a unit change)

    Returns
    -------
    str
        ``-`` where there is no mean
    """
    st = st if isinstance(st, Stats) else Stats.from_dict(st)
    mean, sd = st.mean, st.sd
    if not math.isfinite(mean):
        return "-"
    return fmt(mean, spec, scale) + (
        "" if not math.isfinite(sd) else " ± " + fmt(sd, spec.replace("+", ""), scale)
    )
