"""The residence-time table: one schema for the thesis's data and the simulator's output.

One row per seeded tracer per test. Columns (SI units, names carry the unit):

=========== ======= ==========================================================================
column      type    meaning
=========== ======= ==========================================================================
test        str     test name (``BDC1`` ..., or ``<scenario>-seed<N>`` for a synthetic run)
level       int     seeding level, 1 = lowest
z_m         float   nominal height of the level above the floor [m]
offset_m    float   horizontal position from the outlet centre line [m]: signed ``x`` in planar
                    data, the radius ``r`` (>= 0) in axisymmetric data
tracer      int     tracer number within its level (thesis numbering, or left to right)
residence_s float   time from opening the outlet to the tracer leaving [s]; empty = never left
                    or not recovered (never zero, never a number standing for "missing")
ring        int     optional: index of the offset magnitude (0 = centre line); the thesis's
                    "circle"; empty when not applicable
=========== ======= ==========================================================================

A CSV file may start with ``# key: value`` lines: ``# geometry: {json}`` carries the geometry
the offsets refer to (see :func:`geometry_dict`), ``# experiment: {json}`` what an
experimenter records beside the times (:class:`silo_io.experiment.Experiment`), ``# source:``
where the numbers came from.
Both writer and reader live here, so the thesis loader and ``silo run`` cannot drift apart.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from silo_io.experiment import Experiment

REQUIRED_COLUMNS = ("test", "level", "z_m", "offset_m", "tracer", "residence_s")
OPTIONAL_COLUMNS = ("ring",)
COLUMNS = REQUIRED_COLUMNS + OPTIONAL_COLUMNS
_TYPES = {
    "test": str,
    "level": int,
    "z_m": float,
    "offset_m": float,
    "tracer": int,
    "residence_s": float,
    "ring": int,
}
_NULLABLE = {"residence_s", "ring"}
#: Columns whose names say another unit: a table in mm or hours must be converted on load.
_WRONG_UNITS = {
    "z_mm": "z_m",
    "offset_mm": "offset_m",
    "r_mm": "offset_m",
    "x_mm": "offset_m",
    "residence_h": "residence_s",
    "residence_hr": "residence_s",
    "residence_min": "residence_s",
}


class TableError(ValueError):
    """A residence-time table is malformed; the message names file, row and column."""


@dataclass(frozen=True)
class ResidenceTable:
    """Residence times of seeded tracers, column arrays of equal length.

    Attributes
    ----------
    test : (n,) str
    level, tracer : (n,) int
    z_m, offset_m : (n,) float [m]
    residence_s : (n,) float [s], NaN where the tracer never left or was not recovered
    ring : (n,) int, -1 where not applicable
    geometry : dict, see :func:`geometry_dict`
    meta : dict of further ``# key: value`` header lines
    experiment : :class:`Experiment` (every field None when not recorded)
    """

    test: np.ndarray
    level: np.ndarray
    z_m: np.ndarray
    offset_m: np.ndarray
    tracer: np.ndarray
    residence_s: np.ndarray
    ring: np.ndarray
    geometry: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    experiment: Experiment = field(default_factory=lambda: Experiment())

    def __len__(self) -> int:
        return len(self.test)

    @property
    def tests(self) -> list[str]:
        return list(dict.fromkeys(self.test.tolist()))

    def select(self, mask: np.ndarray) -> ResidenceTable:
        """The rows of a mask, headers kept.

        Parameters
        ----------
        mask : a boolean mask (or indices) over the rows

        Returns
        -------
        ResidenceTable
        """
        return ResidenceTable(
            *(getattr(self, c)[mask] for c in COLUMNS),
            geometry=self.geometry,
            meta=self.meta,
            experiment=self.experiment,
        )

    def for_test(self, name: str) -> ResidenceTable:
        """One test's rows.

        Parameters
        ----------
        name : the test

        Returns
        -------
        ResidenceTable
        """
        return self.select(self.test == name)

    @classmethod
    def from_rows(
        cls,
        rows: Iterable[dict[str, Any]],
        geometry: dict | None = None,
        meta: dict | None = None,
        experiment: Experiment | None = None,
    ) -> ResidenceTable:
        """A table from row mappings (missing ``residence_s``: never left; missing ``ring``: -1).

        Parameters
        ----------
        rows : one mapping a marker, keyed by :data:`COLUMNS`
        geometry : the ``# geometry`` header (:func:`geometry_dict`)
        meta : other ``# key: value`` header lines
        experiment : the ``# experiment`` header

        Returns
        -------
        ResidenceTable
        """
        rows = list(rows)
        cols = {}
        for c in COLUMNS:
            vals = [r.get(c) for r in rows]
            if c == "residence_s":
                cols[c] = np.array([np.nan if v is None else float(v) for v in vals], float)
            elif c == "ring":
                cols[c] = np.array([-1 if v is None else int(v) for v in vals], int)
            elif _TYPES[c] is str:
                cols[c] = np.array([str(v) for v in vals], dtype=object)
            else:
                cols[c] = np.array(vals, dtype=_TYPES[c])
        return cls(
            **cols,
            geometry=dict(geometry or {}),
            meta=dict(meta or {}),
            experiment=experiment or Experiment(),
        )

    @classmethod
    def concat(cls, tables: list[ResidenceTable]) -> ResidenceTable:
        """Tables one after another, the first one's headers kept (the repeats of one scenario).

        Parameters
        ----------
        tables : at least one table

        Returns
        -------
        ResidenceTable
        """
        if not tables:
            raise ValueError("no tables to concatenate")
        return cls(
            *(np.concatenate([getattr(t, c) for t in tables]) for c in COLUMNS),
            geometry=tables[0].geometry,
            meta=tables[0].meta,
            experiment=tables[0].experiment,
        )


def geometry_dict(kind: str, **values: float) -> dict[str, Any]:
    """The geometry header of a table.

    Parameters
    ----------
    kind : ``"planar"`` (keys ``width_m``, ``outlet_centre_m``, ``outlet_width_m``, offsets
        measured from the outlet centre line), ``"axisymmetric"`` or ``"half-cylinder"`` (keys
        ``radius_m``, ``outlet_diameter_m``, ``outlet_offset_m``)
    **values : those keys [m]

    Returns
    -------
    dict
    """
    if kind not in ("planar", "axisymmetric", "half-cylinder"):
        raise ValueError(
            f"geometry kind: expected planar, axisymmetric or half-cylinder, got {kind!r}"
        )
    return {"kind": kind, **values}


def _fmt(value: Any, column: str) -> str:
    if column in _NULLABLE and (
        value is None
        or (isinstance(value, float) and math.isnan(value))
        or (column == "ring" and value == -1)
    ):
        return ""
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def write_table(table: ResidenceTable, path: str | Path) -> None:
    """Write a table as CSV with ``# key: value`` header lines.

    Parameters
    ----------
    table : the table
    path : the file
    """
    path = Path(path)
    buf = io.StringIO()
    if table.geometry:
        buf.write(f"# geometry: {json.dumps(table.geometry, sort_keys=True)}\n")
    if table.experiment:
        buf.write(f"# experiment: {json.dumps(table.experiment.to_dict(), sort_keys=True)}\n")
    for k, v in table.meta.items():
        if k != "rows":
            buf.write(f"# {k}: {v}\n")
    buf.write(f"# rows: {len(table)}\n")  # read_table checks it: a cut file is an error
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for i in range(len(table)):
        w.writerow([_fmt(getattr(table, c)[i], c) for c in COLUMNS])
    path.write_text(buf.getvalue())


def read_table(path: str | Path) -> ResidenceTable:
    """Read a table, validating every cell.

    Parameters
    ----------
    path : the CSV file

    Returns
    -------
    ResidenceTable

    Raises
    ------
    TableError
        ``<file>: row N, column C: <what was expected>`` for a malformed cell, a missing
        column, a column in the wrong unit, or a tracer listed twice in one test and level.
    """
    path = Path(path)
    text = path.read_text()
    return parse_table(text, where=str(path))


def parse_table(text: str, where: str = "<table>") -> ResidenceTable:
    """Parse a table's CSV text (:func:`read_table` of text in memory).

    Parameters
    ----------
    text : the CSV text, ``# key: value`` header lines first
    where : the source's name in error messages

    Returns
    -------
    ResidenceTable

    Raises
    ------
    TableError
    """
    lines = text.splitlines()
    meta, body_start = _header_lines(lines)
    geometry, experiment = _json_headers(meta, where)
    reader = csv.reader(lines[body_start:])
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise TableError(
            f"{where}: expected a header row with columns {', '.join(REQUIRED_COLUMNS)}"
        ) from None
    index = _column_index(header, where)
    rows = []
    seen: dict[tuple, int] = {}
    for rowno, cells in enumerate(reader, start=body_start + 2):
        if not cells or all(not c.strip() for c in cells):
            continue
        if len(cells) != len(header):
            raise TableError(
                f"{where}: row {rowno}: expected {len(header)} cells, got {len(cells)}"
            )
        row: dict[str, Any] = {
            c: _parse_cell(cells[index[c]].strip(), c, where, rowno) for c in COLUMNS if c in index
        }
        key = (row["test"], row["level"], row["tracer"])
        if key in seen:
            raise TableError(
                f"{where}: row {rowno}, column tracer: tracer {row['tracer']} of "
                f"test {row['test']} level {row['level']} already given in row {seen[key]}"
            )
        seen[key] = rowno
        _check_row(row, geometry, experiment, where, rowno)
        rows.append(row)
    declared = meta.pop("rows", None)
    if declared is not None and declared.strip() != str(len(rows)):
        raise TableError(
            f"{where}: header 'rows' says {declared.strip()} rows, the file has "
            f"{len(rows)} (cut short or edited?)"
        )
    return ResidenceTable.from_rows(rows, geometry=geometry, meta=meta, experiment=experiment)


def _header_lines(lines: list[str]) -> tuple[dict[str, str], int]:
    """The leading ``# key: value`` lines as a dict, and the index of the first other line."""
    meta: dict[str, str] = {}
    body_start = 0
    for i, line in enumerate(lines):
        if not line.startswith("#"):
            break
        key, _, value = line[1:].partition(":")
        meta[key.strip()] = value.strip()
        body_start = i + 1
    return meta, body_start


def _json_headers(meta: dict[str, str], where: str) -> tuple[dict, Experiment]:
    """The ``geometry`` and ``experiment`` header lines (JSON), taken out of ``meta``."""
    geometry, experiment = {}, Experiment()
    if "geometry" in meta:
        try:
            geometry = json.loads(meta.pop("geometry"))
        except json.JSONDecodeError as exc:
            raise TableError(f"{where}: header 'geometry': expected JSON ({exc.msg})") from None
        if not isinstance(geometry, dict):
            raise TableError(
                f"{where}: header 'geometry': expected a JSON object, got {type(geometry).__name__}"
            )
    if "experiment" in meta:
        try:
            experiment = Experiment.from_dict(json.loads(meta.pop("experiment")))
        except json.JSONDecodeError as exc:
            raise TableError(f"{where}: header 'experiment': expected JSON ({exc.msg})") from None
        except (ValueError, TypeError) as exc:
            raise TableError(f"{where}: header {exc}") from None
    return geometry, experiment


def _column_index(header: list[str], where: str) -> dict[str, int]:
    """Column name -> position, after the header's checks (no column twice, no non-SI unit,
    every required column present)."""
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise TableError(f"{where}: header: column(s) {', '.join(dup)} given twice")
    for h in header:
        if h in _WRONG_UNITS:
            raise TableError(
                f"{where}: column {h}: wrong unit; expected {_WRONG_UNITS[h]} in SI "
                f"units (convert when loading)"
            )
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise TableError(f"{where}: header: missing column(s) {', '.join(missing)}")
    return {h: i for i, h in enumerate(header)}


#: A residence time beyond this many discharge times is an error, not a late marker.
HORIZON_FACTOR = 2.0


def _check_row(row: dict, geometry: dict, experiment: Experiment, where: str, rowno: int) -> None:
    """Cells that are well-formed but impossible: offsets outside the silo, residence times
    far beyond the discharge."""
    off = row["offset_m"]
    tol = 1e-9
    if geometry.get("kind") == "planar" and {"width_m", "outlet_centre_m"} <= set(geometry):
        lo, hi = -geometry["outlet_centre_m"], geometry["width_m"] - geometry["outlet_centre_m"]
        if not lo - tol <= off <= hi + tol:
            raise TableError(
                f"{where}: row {rowno}, column offset_m: expected an offset inside "
                f"the silo [{lo:.4g}, {hi:.4g}] m, got {off!r}"
            )
    elif "radius_m" in geometry:
        r = geometry["radius_m"] + abs(geometry.get("outlet_offset_m", 0.0))
        if abs(off) > r + tol:
            raise TableError(
                f"{where}: row {rowno}, column offset_m: expected |offset| <= "
                f"{r:.4g} m (the silo's radius), got {off!r}"
            )
    t, T = row.get("residence_s"), experiment.discharge_time_s
    if t is not None and T and t > HORIZON_FACTOR * T:
        raise TableError(
            f"{where}: row {rowno}, column residence_s: {t!r} s is beyond "
            f"{HORIZON_FACTOR:g} x the discharge time ({T:g} s)"
        )


def _parse_cell(raw: str, column: str, where: str, rowno: int) -> Any:
    kind = _TYPES[column]
    if raw == "":
        if column in _NULLABLE:
            return None
        raise TableError(f"{where}: row {rowno}, column {column}: empty; expected {kind.__name__}")
    try:
        value = kind(raw)
    except ValueError:
        raise TableError(
            f"{where}: row {rowno}, column {column}: expected {kind.__name__}, got {raw!r}"
        ) from None
    if kind is float and not math.isfinite(value):
        raise TableError(
            f"{where}: row {rowno}, column {column}: expected a finite number, got {raw!r}"
        )
    if column == "residence_s" and value <= 0:
        raise TableError(
            f"{where}: row {rowno}, column residence_s: expected a time > 0 (a "
            f"marker leaves after the outlet opens), got {raw!r}"
        )
    if column in ("level", "tracer") and value < 1:
        raise TableError(
            f"{where}: row {rowno}, column {column}: expected an integer >= 1, got {raw!r}"
        )
    if column == "z_m" and value < 0:
        raise TableError(f"{where}: row {rowno}, column z_m: expected a height >= 0, got {raw!r}")
    return value
