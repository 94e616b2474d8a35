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
    """Write one synthetic experiment (module docstring).

    Parameters
    ----------
    folder : the folder (made if missing)
    table : the residence times, with their ``experiment`` header
    surface : the log's ``/truth/surface`` messages (``t_s`` [s], ``x_m``, ``z_m`` [m])

    Returns
    -------
    pathlib.Path
        the folder
    """
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    write_table(table, d / RESIDENCE_FILE)
    rec = table.experiment.discharge_record
    samples = zip(rec.t_s, rec.volume_m3) if rec is not None else ()
    _write_columns(d / DISCHARGE_FILE, ("t_s", "volume_m3"), samples)
    rows = ((s["t_s"], x, z) for s in surface for x, z in zip(s["x_m"], s["z_m"]))
    _write_columns(d / SURFACE_FILE, ("t_s", "x_m", "z_m"), rows)
    return d


def read_experiment(folder: str | Path) -> SyntheticExperiment:
    """Read a folder written by :func:`write_experiment`.

    Parameters
    ----------
    folder : the folder

    Returns
    -------
    SyntheticExperiment

    Raises
    ------
    TableError
        naming file, row and column of a bad cell
    """
    d = Path(folder)
    table = read_table(d / RESIDENCE_FILE)
    dis = _read_columns(d / DISCHARGE_FILE, ("t_s", "volume_m3"), blank_ok=())
    _check_discharge(d / DISCHARGE_FILE, dis)
    surf = _read_columns(d / SURFACE_FILE, ("t_s", "x_m", "z_m"), blank_ok=("z_m",))
    _check_surface(d / SURFACE_FILE, surf, table.geometry)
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
        w.writerow(
            [
                "" if v is None or (isinstance(v, float) and math.isnan(v)) else repr(float(v))
                for v in row
            ]
        )
    path.write_text(buf.getvalue())


def _check_discharge(path: Path, dis: dict) -> None:
    """A load cell's record: times >= 0 and increasing, volume >= 0 and never decreasing."""
    t, v = dis["t_s"], dis["volume_m3"]
    for i in range(len(t)):
        row = i + 2
        if t[i] < 0 or v[i] < 0:
            col = "t_s" if t[i] < 0 else "volume_m3"
            raise TableError(
                f"{path} row {row}, column {col}: expected a value >= 0, got {dis[col][i]!r}"
            )
        if i and t[i] <= t[i - 1]:
            raise TableError(
                f"{path} row {row}, column t_s: expected times increasing, got "
                f"{t[i]!r} after {t[i - 1]!r}"
            )
        if i and v[i] < v[i - 1]:
            raise TableError(
                f"{path} row {row}, column volume_m3: expected a discharged volume "
                f"that never decreases, got {v[i]!r} after {v[i - 1]!r}"
            )


def _check_surface(path: Path, surf: dict, geometry: dict) -> None:
    """Surface traces: times >= 0, x across the silo (inside its width when the table's
    geometry gives one), heights >= 0."""
    width = geometry.get("width_m") or 2 * geometry.get("radius_m", math.inf)
    for col, lo, hi in (
        ("t_s", 0.0, math.inf),
        ("x_m", 0.0, width),
        ("z_m", 0.0, math.inf),
    ):
        v = surf[col]
        bad = np.nonzero(np.isfinite(v) & ((v < lo - 1e-9) | (v > hi + 1e-9)))[0]
        if len(bad):
            i = int(bad[0])
            span = (
                f"in [0, {hi:g}] m (the silo's width)" if col == "x_m" and hi < math.inf else ">= 0"
            )
            raise TableError(
                f"{path} row {i + 2}, column {col}: expected a value {span}, got {v[i]!r}"
            )


def _read_columns(path: Path, names: tuple, blank_ok: tuple = ()) -> dict[str, np.ndarray]:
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
            if not cell and n not in blank_ok:
                raise TableError(f"{path} row {i}, column {n}: empty; expected a number")
            try:
                value = float(cell) if cell else math.nan
            except ValueError:
                raise TableError(
                    f"{path} row {i}, column {n}: expected a number, got {cell!r}"
                ) from None
            if cell and not math.isfinite(value):
                raise TableError(
                    f"{path} row {i}, column {n}: expected a finite number, got {cell!r}"
                )
            cols[n].append(value)
    return {n: np.array(v, float) for n, v in cols.items()}
