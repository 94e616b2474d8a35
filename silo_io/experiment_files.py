"""The synthetic experiment on disk: what a real tracer test leaves an experimenter.

A folder per run (``silo validate`` writes ``OUT/experiments/<run>/``):

======================== ==================================================================
file                     content
======================== ==================================================================
``residence_times.csv``  the markers' residence times, through the measurement model, in the
                         shared schema (:mod:`silo_io.residence_table`); its ``experiment``
                         header carries fill height, rates, discharge time, repose angle
                         and the discharge record
``discharge_record.csv`` columns ``t_s``, ``volume_m3``: bulk volume at rest packing
                         discharged since opening [m^3; planar m^2 per metre] (a load cell's
                         record; the same numbers as the header's, for plotting)
``surface_profiles.csv`` columns ``t_s``, ``x_m``, ``z_m``: the top surface as traced through
                         the wall at each logged time, ``x`` across the silo from its left
                         wall [m], ``z`` above the floor [m]; empty ``z`` where no solid
======================== ==================================================================

Writer and reader both live here (the residence table's own contract is reused, not copied).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .residence_table import ResidenceTable, TableError, read_table, write_table

RESIDENCE_FILE = "residence_times.csv"
DISCHARGE_FILE = "discharge_record.csv"
SURFACE_FILE = "surface_profiles.csv"


@dataclass(frozen=True)
class SyntheticExperiment:
    """One synthetic experiment read back.

    Attributes
    ----------
    table : the residence times (:class:`~silo_io.residence_table.ResidenceTable`)
    discharge_t_s, discharge_volume_m3 : (n,) the discharge record [s], [m^3 or m^2/m]
    surface : list of ``{"t_s": float, "x_m": (m,), "z_m": (m,)}`` profiles [s], [m]
    """

    table: ResidenceTable
    discharge_t_s: np.ndarray
    discharge_volume_m3: np.ndarray
    surface: list


def write_experiment(folder: str | Path, table: ResidenceTable, surface: list[dict]) -> Path:
    """Write one synthetic experiment (module docstring); ``surface`` holds the log's
    ``/truth/surface`` messages (``t_s``, ``x_m``, ``z_m``). Returns the folder."""
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    write_table(table, d / RESIDENCE_FILE)
    rec = table.experiment.get("discharge_record", {"t_s": [], "volume_m3": []})
    _write_columns(d / DISCHARGE_FILE, ("t_s", "volume_m3"), zip(rec["t_s"], rec["volume_m3"]))
    rows = ((s["t_s"], x, z) for s in surface for x, z in zip(s["x_m"], s["z_m"]))
    _write_columns(d / SURFACE_FILE, ("t_s", "x_m", "z_m"), rows)
    return d


def read_experiment(folder: str | Path) -> SyntheticExperiment:
    """Read a folder written by :func:`write_experiment`; a bad cell is a :class:`TableError`
    naming file, row and column."""
    d = Path(folder)
    table = read_table(d / RESIDENCE_FILE)
    dis = _read_columns(d / DISCHARGE_FILE, ("t_s", "volume_m3"))
    surf = _read_columns(d / SURFACE_FILE, ("t_s", "x_m", "z_m"))
    profiles = []
    for t in dict.fromkeys(surf["t_s"].tolist()):
        m = surf["t_s"] == t
        profiles.append({"t_s": float(t), "x_m": surf["x_m"][m], "z_m": surf["z_m"][m]})
    return SyntheticExperiment(table, dis["t_s"], dis["volume_m3"], profiles)


def _write_columns(path: Path, names: tuple, rows) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in rows:
        w.writerow(["" if v is None or (isinstance(v, float) and math.isnan(v)) else repr(float(v))
                    for v in row])
    path.write_text(buf.getvalue())


def _read_columns(path: Path, names: tuple) -> dict[str, np.ndarray]:
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise TableError(f"{path}: cannot read ({exc.strerror})") from None
    reader = csv.reader(lines)
    header = next(reader, None)
    if header is None or tuple(h.strip() for h in header) != names:
        raise TableError(f"{path}: expected the header row {','.join(names)}, got {header}")
    cols: dict[str, list] = {n: [] for n in names}
    for i, row in enumerate(reader, start=2):
        if len(row) != len(names):
            raise TableError(f"{path} row {i}: expected {len(names)} cells, got {len(row)}")
        for n, cell in zip(names, row):
            cell = cell.strip()
            try:
                cols[n].append(float(cell) if cell else math.nan)
            except ValueError:
                raise TableError(f"{path} row {i}, column {n}: expected a number, "
                                 f"got {cell!r}") from None
    return {n: np.array(v, float) for n, v in cols.items()}
