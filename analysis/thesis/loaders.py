"""The thesis's tables, transcribed into ``analysis/thesis/data/`` and loaded in SI units.

Each data file starts with ``#`` lines giving its source (table number, units, caption facts),
how blank cells were treated and every correction made while transcribing (``# correction:``
lines). A blank cell is a missing value, never zero.

Here: Tables 3.3, 3.5 and 3.7 (residence times of the concentric, fully and half eccentric
tests), 3.4 (ring statistics), 3.6 (measured FCB radii) and 3.8 (dilation, read by
``read_data_file``). The other tables and the scalar facts: :mod:`analysis.thesis.tables`.
"""

from __future__ import annotations

import csv
import math
from importlib import resources

import numpy as np

from silo_io.experiment import Experiment
from silo_io.residence_table import ResidenceTable, TableError, geometry_dict

#: The model silo (Sec. 3.2.1.2): half cylinder of 650 mm diameter, semicircular 65 mm outlet.
MODEL_SILO_RADIUS_M = 0.325
MODEL_SILO_OUTLET_DIAMETER_M = 0.065
#: Seeding levels every 100 mm (Sec. 3.4.1) and circle radii (Sec. 3.2.3, Fig. 3.6) [m].
LEVEL_SPACING_M = 0.100
CIRCLE_RADIUS_M = {5: 0.300, 4: 0.240, 3: 0.180, 2: 0.120, 1: 0.060, 0: 0.0}


def circle_of(tracer: int) -> int:
    """The circle of a template tracer: 1-5 -> Circle 5, ..., 21-25 -> Circle 1, 26 -> 0.

    Parameters
    ----------
    tracer : the template tracer, 1..26 (Fig. 3.6)

    Returns
    -------
    int
    """
    if not 1 <= tracer <= 26:
        raise ValueError(f"tracer {tracer}: expected 1..26 (the seeding template, Fig. 3.6)")
    return 0 if tracer == 26 else 5 - (tracer - 1) // 5


def data_path(name: str):
    """A shipped data file.

    Parameters
    ----------
    name : the file's name in ``analysis/thesis/data``

    Returns
    -------
    importlib.resources.abc.Traversable
    """
    return resources.files("analysis.thesis") / "data" / name


def read_data_file(
    name: str, text: str | None = None
) -> tuple[list[str], list[dict[str, str]], list[int]]:
    """A data file's comment lines and rows.

    Parameters
    ----------
    name : the file's name in ``analysis/thesis/data``
    text : the file's content to read instead of the shipped file's (for checking edited
        copies; None: the shipped file)

    Returns
    -------
    comments : list of str
    rows : list of dict
        column -> the raw string
    line_numbers : list of int
        the file line of each row
    """
    if text is None:
        text = data_path(name).read_text()
    comments, body, linenos = [], [], []
    for i, line in enumerate(text.splitlines(), start=1):
        if line.startswith("#"):
            comments.append(line[1:].strip())
        elif line.strip():
            body.append(line)
            linenos.append(i)
    reader = csv.DictReader(body)
    rows = list(reader)
    return comments, rows, linenos[1:]


def parse_number(raw: str, name: str, lineno: int, column: str, what: str = "a time") -> float:
    """A cell as a float >= 0, NaN when blank.

    Parameters
    ----------
    raw : the cell's text
    name : the file's name, for the message
    lineno : the row's line in the file
    column : the column's name
    what : the quantity, for the message

    Returns
    -------
    float

    Raises
    ------
    TableError
        one line naming file, row and column
    """
    raw = (raw or "").strip()
    if raw == "":
        return math.nan
    try:
        v = float(raw)
    except ValueError:
        raise TableError(
            f"{name}: row {lineno}, column {column}: expected a number or a blank, got {raw!r}"
        ) from None
    if not math.isfinite(v) or v < 0:
        raise TableError(
            f"{name}: row {lineno}, column {column}: expected {what} >= 0, got {raw!r}"
        )
    return v


#: Assumed angles of the template's five radial lines (Fig. 3.6 is a figure; the text says only
#: "5 such radial lines" on the half circle): tracer k of a circle at 45 (k - 1) degrees from the
#: front-wall diameter, the 5th towards the eccentric outlets (their times are the shortest).
TRACER_ANGLE_DEG = {k: 45.0 * (k - 1) for k in range(1, 6)}
#: Outlet-centre distance from the silo axis [m]: fully eccentric = against the wall,
#: R - D/2; half eccentric assumed at eccentricity 0.5, (R - D/2) / 2 (the text gives no number).
OUTLET_OFFSET_M = {
    "concentric": 0.0,
    "fully-eccentric": MODEL_SILO_RADIUS_M - MODEL_SILO_OUTLET_DIAMETER_M / 2,
    "half-eccentric": (MODEL_SILO_RADIUS_M - MODEL_SILO_OUTLET_DIAMETER_M / 2) / 2,
}


def distance_from_outlet(tracer: int, outlet_offset_m: float) -> float:
    """The horizontal distance of a template tracer from the outlet axis (the outlet on the
    radial line of each circle's 5th tracer).

    Parameters
    ----------
    tracer : the template tracer, 1..26
    outlet_offset_m : the outlet's distance from the silo axis [m]

    Returns
    -------
    float
        [m]
    """
    ring = circle_of(tracer)
    r = CIRCLE_RADIUS_M[ring]
    if ring == 0:
        return outlet_offset_m
    theta = math.radians(TRACER_ANGLE_DEG[(tracer - 1) % 5 + 1])
    # outlet at angle 180 deg: |r e_theta - r_o e_180|
    return math.sqrt(r * r + outlet_offset_m**2 + 2 * r * outlet_offset_m * math.cos(theta))


#: what the thesis records beside each model-silo dataset (Sec. 3.2-3.8; thesis_facts.toml)
EXPERIMENT = {
    "concentric": dict(
        fill_height_m=0.870,
        discharge_rate_m3_s=4.97e-4,
        discharge_time_s=246.0,
        angle_of_repose_deg=34.0,
    ),
    "fully-eccentric": dict(
        fill_height_m=0.870,
        discharge_rate_m3_s=5.32e-4,
        discharge_time_s=218.0,
        angle_of_repose_deg=34.0,
    ),
    "half-eccentric": dict(
        fill_height_m=0.870,
        discharge_rate_m3_s=5.24e-4,
        discharge_time_s=232.5,
        angle_of_repose_deg=34.0,
    ),
}


def _load_wide(
    name: str, text: str | None, outlet: str, seeded=lambda test, tracer: True, source: str = ""
) -> ResidenceTable:
    """A wide residence-time file (test, level, t01..t26) as a long table in SI units."""
    _, rows, linenos = read_data_file(name, text)
    expected = ["test", "level"] + [f"t{i:02d}" for i in range(1, 27)]
    header = list(rows[0].keys()) if rows else []
    if header != expected:
        extra = [h for h in header if h not in expected]
        raise TableError(
            f"{name}: header: expected columns test, level, t01..t26 (the template's "
            f"26 tracers, Fig. 3.6), got {', '.join(extra) or 'missing ones'}"
        )
    r_o = OUTLET_OFFSET_M[outlet]
    out, seen = [], set()
    for row, lineno in zip(rows, linenos):
        test = row["test"].strip()
        level = int(parse_number(row["level"], name, lineno, "level"))
        if (test, level) in seen:
            raise TableError(
                f"{name}: row {lineno}, column level: test {test} level {level} given twice"
            )
        seen.add((test, level))
        for tracer in range(1, 27):
            col = f"t{tracer:02d}"
            t = parse_number(row[col], name, lineno, col)
            if not seeded(test, tracer):
                if not math.isnan(t):
                    raise TableError(
                        f"{name}: row {lineno}, column {col}: {test} seeded only the "
                        f"1st, 3rd and 5th tracer of each circle, got {row[col]!r}"
                    )
                continue
            out.append(
                {
                    "test": test,
                    "level": level,
                    "z_m": LEVEL_SPACING_M * level,
                    "offset_m": distance_from_outlet(tracer, r_o),
                    "tracer": tracer,
                    "ring": circle_of(tracer),
                    "residence_s": None if math.isnan(t) else t,
                }
            )
    geom = geometry_dict(
        "half-cylinder",
        radius_m=MODEL_SILO_RADIUS_M,
        outlet_diameter_m=MODEL_SILO_OUTLET_DIAMETER_M,
        outlet_offset_m=r_o,
    )
    return ResidenceTable.from_rows(
        out,
        geometry=geom,
        meta={"source": source},
        experiment=Experiment(**EXPERIMENT[outlet]),
    )


def load_table_3_3(text: str | None = None) -> ResidenceTable:
    """Table 3.3: residence times of BDC1-3 (concentric), one row per seeded tracer.

    Parameters
    ----------
    text : the file's content to read instead of the shipped file's (for checking edited
        copies; None: the shipped file)

    Returns
    -------
    ResidenceTable
        SI units (``z_m`` = 0.1 m x level, ``offset_m`` the distance from the outlet axis, here
        the circle radius, ``ring`` the circle number, 0 at the centre) with the half-cylinder
        geometry. A blank cell is kept with ``residence_s`` NaN, except BDC3's unseeded slots,
        which are left out.
    """

    def seeded(test, tracer):
        return test != "BDC3" or tracer == 26 or (tracer - 1) % 5 in (0, 2, 4)

    return _load_wide("table_3_3_bdc.csv", text, "concentric", seeded, "Zhang (1997) Table 3.3")


def load_table_3_5(text: str | None = None) -> ResidenceTable:
    """Table 3.5: BDE1-2 (fully eccentric).

    Parameters
    ----------
    text : the file's content to read instead of the shipped file's (for checking edited
        copies; None: the shipped file)

    Returns
    -------
    ResidenceTable
        ``offset_m`` the distance from the outlet axis (template angles and outlet position:
        :data:`TRACER_ANGLE_DEG`, :data:`OUTLET_OFFSET_M`)
    """
    return _load_wide("table_3_5_bde.csv", text, "fully-eccentric", source="Zhang (1997) Table 3.5")


def load_table_3_7(text: str | None = None) -> ResidenceTable:
    """Table 3.7: BDH1-2 (half eccentric).

    Parameters
    ----------
    text : the file's content to read instead of the shipped file's (for checking edited
        copies; None: the shipped file)

    Returns
    -------
    ResidenceTable
        offsets as in :func:`load_table_3_5`
    """
    return _load_wide("table_3_7_bdh.csv", text, "half-eccentric", source="Zhang (1997) Table 3.7")


def load_table_3_4() -> dict[tuple[int, str, int], float]:
    """Table 3.4, the ring statistics of BDC1-3; blank cells are left out.

    Returns
    -------
    dict
        ``(level, statistic, circle)`` -> value: ``stdev`` [s], ``average`` [s] or ``cov`` [%]
    """
    name = "table_3_4_cov.csv"
    _, rows, linenos = read_data_file(name)
    out = {}
    for row, lineno in zip(rows, linenos):
        level = int(parse_number(row["level"], name, lineno, "level"))
        stat = row["statistic"].strip()
        if stat not in ("stdev", "average", "cov"):
            raise TableError(
                f"{name}: row {lineno}, column statistic: expected stdev, average "
                f"or cov, got {stat!r}"
            )
        for c in range(1, 6):
            v = parse_number(row[f"circle{c}"], name, lineno, f"circle{c}")
            if not math.isnan(v):
                out[(level, stat, c)] = v
    return out


def ring_statistics(table: ResidenceTable, ddof: int = 1) -> dict[tuple[int, str, int], float]:
    """Per level and circle, pooled over every test, the statistics of the recorded residence
    times (blanks skipped).

    Parameters
    ----------
    table : the markers
    ddof : the standard deviation's delta degrees of freedom (1: sample)

    Returns
    -------
    dict
        ``(level, statistic, circle)`` -> ``stdev`` [s], ``average`` [s] or
        ``cov`` = 100 stdev / average [%]
    """
    out = {}
    for level in np.unique(table.level):
        for c in range(1, 6):
            m = (table.level == level) & (table.ring == c) & np.isfinite(table.residence_s)
            v = table.residence_s[m]
            if len(v) < 2:
                continue
            sd, mean = float(np.std(v, ddof=ddof)), float(np.mean(v))
            out[(int(level), "stdev", c)] = sd
            out[(int(level), "average", c)] = mean
            out[(int(level), "cov", c)] = 100 * sd / mean
    return out


def load_table_3_6() -> dict[str, np.ndarray]:
    """Table 3.6: the fully developed FCB of the model silo (printed in mm).

    Returns
    -------
    dict of str to numpy.ndarray
        ``z_m`` [m], the concentric FCB radius ``concentric_m`` and the eccentric one's
        equivalent radius ``eccentric_m`` [m]
    """
    name = "table_3_6_fcb.csv"
    _, rows, linenos = read_data_file(name)
    cols = {"z_m": "z_mm", "concentric_m": "concentric_mm", "eccentric_m": "eccentric_mm"}
    return {
        k: np.array([parse_number(r[c], name, n, c) / 1000 for r, n in zip(rows, linenos)])
        for k, c in cols.items()
    }


def front_wall_position(table: ResidenceTable) -> np.ndarray:
    """The signed position along the front-wall diameter of each template tracer on it (the 1st
    radial line at +r, the 5th, towards the eccentric outlets, at -r; the centre at 0).

    Parameters
    ----------
    table : a table of the model silo's template

    Returns
    -------
    numpy.ndarray
        [m]; NaN for tracers off the wall
    """
    out = np.full(len(table), np.nan)
    for i, tr in enumerate(table.tracer):
        ring = circle_of(int(tr))
        line = (int(tr) - 1) % 5 + 1
        if ring == 0:
            out[i] = 0.0
        elif line in (1, 5):
            out[i] = CIRCLE_RADIUS_M[ring] * (1 if line == 1 else -1)
    return out
