"""Loaders for the thesis tables other than the model silo's residence times (those are in
:mod:`analysis.thesis.loaders`): pellet sizes and properties (Tables 3.1, 3.2), the full-scale test PCB
(Tables 4.1-4.3, and the remaining-volume polynomial Eq. (6.3)), kinematic constants (Tables 5.1, 5.2), the
inverse-analysis input and results (Tables 8.1-8.4), and the scalar facts (``thesis_facts.toml``).

Every loader returns SI units: the files keep the units printed in the thesis, named by a
suffix on each column (``_mm``, ``_hr``, ...), and :func:`require_columns` rejects a file whose
column carries the right quantity in another unit with a one-line error.
"""

from __future__ import annotations

import math
import tomllib
from functools import cache

import numpy as np

from analysis.thesis.loaders import data_path, parse_number, read_data_file
from silo_io.experiment import Experiment
from silo_io.residence_table import ResidenceTable, TableError, geometry_dict

#: column-name unit suffixes understood in the data files, and their factor to SI
UNIT_FACTORS = {
    "mm": 1e-3,
    "m": 1.0,
    "s": 1.0,
    "hr": 3600.0,
    "cm3": 1e-6,
    "pct": 1.0,
    "deg": 1.0,
    "s2": 1.0,
    "kg_m3": 1.0,
}


def _split_unit(column: str) -> tuple[str, str | None]:
    for unit in sorted(UNIT_FACTORS, key=len, reverse=True):
        if column.endswith("_" + unit):
            return column[: -len(unit) - 1], unit
    return column, None


def require_columns(name: str, header: list[str], expected: list[str]) -> None:
    """Refuse a data file that lacks a column; a column with the right stem and another unit
    suffix is reported as a unit mismatch.

    Parameters
    ----------
    name : the file's name, for the message
    header : its columns
    expected : the columns needed

    Raises
    ------
    TableError
        one line naming the file and the column
    """
    for col in expected:
        if col in header:
            continue
        stem, unit = _split_unit(col)
        for h in header:
            h_stem, h_unit = _split_unit(h)
            if h_stem == stem and h_unit != unit:
                raise TableError(
                    f"{name}: header, column {h}: expected unit {unit} "
                    f"(column {col}, as printed in the thesis), got {h_unit}"
                )
        raise TableError(f"{name}: header: missing column {col}")


def _cell(raw: str, name: str, lineno: int, column: str) -> float:
    return parse_number(raw, name, lineno, column, what="a finite number")


def load_numeric(
    name: str, text: str | None = None, key: str | None = None
) -> dict[str, np.ndarray]:
    """Every numeric column of a data file, in SI units, the unit suffix dropped from its name
    (``diameter_mm`` -> ``diameter``); columns without a known suffix are kept as printed.

    Parameters
    ----------
    name : the file's name in ``analysis/thesis/data``
    text : the file's content to read instead of the shipped file's (for checking edited
        copies; None: the shipped file)
    key : a text column kept as strings

    Returns
    -------
    dict of str to numpy.ndarray
        column -> values
    """
    _, rows, linenos = read_data_file(name, text)
    header = list(rows[0].keys()) if rows else []
    out: dict[str, np.ndarray] = {}
    for col in header:
        if col == key:
            out[col] = np.array([r[col].strip() for r in rows])
            continue
        stem, unit = _split_unit(col)
        f = UNIT_FACTORS.get(unit, 1.0)
        out[stem if unit else col] = np.array(
            [_cell(r[col], name, n, col) * f for r, n in zip(rows, linenos)]
        )
    return out


# ---------------------------------------------------------------- Tables 3.1, 3.2, 4.1, 5.x


def load_table_3_1(text: str | None = None) -> dict[str, np.ndarray]:
    """Table 3.1: the 50 pellets' sizes.

    Parameters
    ----------
    text : the file's content to read instead of the shipped file's (for checking edited
        copies; None: the shipped file)

    Returns
    -------
    dict of str to numpy.ndarray
        ``pellet`` number, ``diameter`` and ``thickness`` [m]
    """
    name = "table_3_1_pellet_sizes.csv"
    _, rows, _ = read_data_file(name, text)
    require_columns(name, list(rows[0].keys()), ["pellet", "diameter_mm", "thickness_mm"])
    t = load_numeric(name, text)
    pellets = t["pellet"].astype(int)
    if len(set(pellets)) != len(pellets):
        dup = sorted({p for p in pellets if list(pellets).count(p) > 1})
        raise TableError(f"{name}: column pellet: pellet {dup[0]} given twice")
    return t


def load_table_3_2() -> dict[str, float]:
    """Table 3.2, the pellets' properties, in SI.

    Returns
    -------
    dict of str to float
        property -> value (lengths [m], densities [kg/m^3], angles [deg], CoVs [%])
    """
    name = "table_3_2_pellet_properties.csv"
    _, rows, linenos = read_data_file(name)
    factors = {"mm": 1e-3, "kg/m^3": 1.0, "-": 1.0, "%": 1.0, "deg": 1.0}
    out = {}
    for r, n in zip(rows, linenos):
        unit = r["unit"].strip()
        if unit not in factors:
            raise TableError(
                f"{name}: row {n}, column unit: expected one of {', '.join(factors)}, got {unit!r}"
            )
        out[r["property"].strip()] = _cell(r["value"], name, n, "value") * factors[unit]
    return out


def load_table_4_1() -> dict[str, dict[str, float]]:
    """Table 4.1, the iron-ore pellets' sizes.

    Returns
    -------
    dict
        statistic -> column -> value: ``mean`` and ``stdev`` [m] (printed mm), ``cov`` [%];
        the ``dmax_over_dmin`` column is dimensionless in every row
    """
    name = "table_4_1_iron_ore_sizes.csv"
    _, rows, linenos = read_data_file(name)
    out = {}
    for r, n in zip(rows, linenos):
        stem, unit = _split_unit(r["statistic"].strip())
        f = UNIT_FACTORS.get(unit, 1.0)
        out[stem] = {
            c: _cell(v, name, n, c) * (1.0 if c == "dmax_over_dmin" else f)
            for c, v in r.items()
            if c != "statistic"
        }
    return out


def load_table_5_1() -> dict[str, np.ndarray]:
    """Table 5.1, kinematic constants measured by other workers.

    Returns
    -------
    dict of str to numpy.ndarray
        ``workers``, ``material``, ``size_mm`` (text), ``internal_friction`` [deg] and the
        fitted kinematic constant ``B`` [m]
    """
    name = "table_5_1_kinematic_constant.csv"
    _, rows, linenos = read_data_file(name)
    return {
        "workers": np.array([r["workers"] for r in rows]),
        "material": np.array([r["material"] for r in rows]),
        "size_mm": np.array([r["size_mm"] for r in rows]),
        "internal_friction": np.array(
            [
                _cell(r["internal_friction_deg"], name, n, "internal_friction_deg")
                for r, n in zip(rows, linenos)
            ]
        ),
        "B": np.array([_cell(r["B_mm"], name, n, "B_mm") * 1e-3 for r, n in zip(rows, linenos)]),
    }


def load_table_5_2() -> dict[str, np.ndarray]:
    """Table 5.2, k = B / x.

    Returns
    -------
    dict of str to numpy.ndarray
        ``material``, mean size ``x_mean`` [m] and ``k`` [-]
    """
    return load_numeric("table_5_2_k_values.csv", key="material")


# ---------------------------------------------------------------- the scalar facts


@cache
def thesis_facts() -> dict[str, dict]:
    """The scalar facts of ``thesis_facts.toml``, in SI units (each key names its unit; the
    source is the comment above it in the file).

    Returns
    -------
    dict
        ``model_silo`` and ``full_scale_silo`` -> key -> value
    """
    return tomllib.loads(data_path("thesis_facts.toml").read_text())


def pcb_remaining_volume_m3(t_s) -> np.ndarray:
    """Eq. (6.3): the solid remaining in the full-scale silo.

    Parameters
    ----------
    t_s : time(s) since opening [s]

    Returns
    -------
    numpy.ndarray
        [m^3]
    """
    c = thesis_facts()["full_scale_silo"]["remaining_volume_coeffs_m3_per_hr_k"]
    return np.polynomial.Polynomial(c)(np.asarray(t_s, float) / 3600.0)


def pcb_discharge_rate_m3_s(t_s) -> np.ndarray:
    """Eq. (6.4) = -d(6.3)/dt: the volumetric discharge rate of Test PCB.

    Parameters
    ----------
    t_s : time(s) since opening [s]

    Returns
    -------
    numpy.ndarray
        [m^3/s]
    """
    c = thesis_facts()["full_scale_silo"]["remaining_volume_coeffs_m3_per_hr_k"]
    rate_m3_hr = -np.polynomial.Polynomial(c).deriv()(np.asarray(t_s, float) / 3600.0)
    return rate_m3_hr / 3600.0


# ---------------------------------------------------------------- Tables 4.2, 4.3 (Test PCB)

_PCB_LEVELS = [f"level{k}_hr" for k in range(1, 8)]


def load_table_4_2(text: str | None = None) -> ResidenceTable:
    """Table 4.2: Test PCB's residence times, in SI units.

    Parameters
    ----------
    text : the file's content to read instead of the shipped file's (for checking edited
        copies; None: the shipped file)

    Returns
    -------
    ResidenceTable
        one row per seeded marker (252): ``ring`` 1-5 (0.092 ... 1.84 m), ``offset_m`` the ring
        radius, ``z_m`` the level height (``thesis_facts.toml``: Levels 3 and 5 from the text,
        the others assumed), ``tracer`` = 100 ring + k, k = 1.. in the printed (ascending)
        order, and ``residence_s`` NaN for the markers not detected, appended after the
        detected ones. The geometry is the full cylinder of radius 2.1 m with its 480 mm outlet.
    """
    name = "table_4_2_pcb.csv"
    _, rows, linenos = read_data_file(name, text)
    require_columns(name, list(rows[0].keys()) if rows else [], ["radius_m", "row"] + _PCB_LEVELS)
    facts = thesis_facts()["full_scale_silo"]
    detected = _pcb_detected(name, rows, linenos, facts)
    radii, per_ring, z_level = facts["ring_radius_m"], facts["markers_per_ring"], facts["level_z_m"]
    out = []
    for lv in range(1, 8):
        for ring in range(1, 6):
            times = detected.get((ring, lv), [])
            times = times + [None] * (per_ring[ring - 1] - len(times))
            for k, t in enumerate(times, start=1):
                out.append(
                    {
                        "test": "PCB",
                        "level": lv,
                        "z_m": z_level[lv - 1],
                        "offset_m": radii[ring - 1],
                        "tracer": 100 * ring + k,
                        "ring": ring,
                        "residence_s": t,
                    }
                )
    geom = geometry_dict(
        "axisymmetric",
        radius_m=facts["radius_m"],
        outlet_diameter_m=facts["outlet_diameter_m"],
        outlet_offset_m=0.0,
    )
    # the rate varies ((6.3)-Eq. (6.4), pcb_discharge_rate_m3_s); the header carries its mean
    mean_rate = (
        float(pcb_remaining_volume_m3(0.0) - pcb_remaining_volume_m3(facts["discharge_time_s"]))
        / facts["discharge_time_s"]
    )
    exp = Experiment(
        fill_height_m=facts["fill_height_m"],
        discharge_rate_m3_s=mean_rate,
        discharge_time_s=facts["discharge_time_s"],
        angle_of_repose_deg=facts["angle_of_repose_deg"],
    )
    return ResidenceTable.from_rows(
        out, geometry=geom, meta={"source": "Zhang (1997) Table 4.2"}, experiment=exp
    )


def _pcb_detected(name: str, rows: list, linenos: list, facts: dict) -> dict:
    """Table 4.2's detected markers: (ring, level) -> their residence times [s], in the
    printed order, each row's radius one of the template's rings and no ring over its count."""
    radii, per_ring = facts["ring_radius_m"], facts["markers_per_ring"]
    detected: dict[tuple[int, int], list[float]] = {}
    seen = set()
    for r, n in zip(rows, linenos):
        radius = _cell(r["radius_m"], name, n, "radius_m")
        match = [i for i, x in enumerate(radii) if abs(x - radius) < 1e-9]
        if not match:
            raise TableError(
                f"{name}: row {n}, column radius_m: expected one of the template's "
                f"rings {radii} (Fig. 4.3), got {r['radius_m'].strip()!r}"
            )
        ring = match[0] + 1
        k = int(_cell(r["row"], name, n, "row"))
        if (ring, k) in seen:
            raise TableError(f"{name}: row {n}, column row: ring {radius} m row {k} given twice")
        seen.add((ring, k))
        for lv, col in enumerate(_PCB_LEVELS, start=1):
            v = _cell(r[col], name, n, col)
            if not math.isnan(v):
                got = detected.setdefault((ring, lv), [])
                if len(got) == per_ring[ring - 1]:
                    raise TableError(
                        f"{name}: row {n}, column {col}: more than "
                        f"{per_ring[ring - 1]} markers on ring {radius} m "
                        f"(Sec. 4.2.3)"
                    )
                got.append(v * UNIT_FACTORS["hr"])
    return detected


def load_table_4_3() -> dict[tuple[int, str, int], float]:
    """Table 4.3, Test PCB's ring statistics; blank cells are left out.

    Returns
    -------
    dict
        ``(level, statistic, ring)`` -> ``average`` [s] (printed hr) or ``cov`` [%]
    """
    name = "table_4_3_pcb_rings.csv"
    _, rows, linenos = read_data_file(name)
    require_columns(name, list(rows[0].keys()), ["level", "ring", "mean_hr", "cov_pct"])
    out = {}
    for r, n in zip(rows, linenos):
        lv, ring = int(_cell(r["level"], name, n, "level")), int(_cell(r["ring"], name, n, "ring"))
        mean = _cell(r["mean_hr"], name, n, "mean_hr")
        cov = _cell(r["cov_pct"], name, n, "cov_pct")
        if not math.isnan(mean):
            out[(lv, "average", ring)] = mean * UNIT_FACTORS["hr"]
        if not math.isnan(cov):
            out[(lv, "cov", ring)] = cov
    return out


# ---------------------------------------------------------------- Tables 8.1-8.4


def load_table_8_1() -> dict[str, np.ndarray]:
    """Table 8.1, the model silo's mean residence times per ring.

    Returns
    -------
    dict of str to numpy.ndarray
        ``z_m`` (8,) [m], ``r_m`` (6,) [m] and ``residence_s`` (8, 6) [s], NaN where blank
    """
    name = "table_8_1_mean_residence.csv"
    _, rows, linenos = read_data_file(name)
    cols = [c for c in rows[0] if c != "z_mm"]
    r = np.array([float(c[1:]) * 1e-3 for c in cols])
    z = np.array([_cell(row["z_mm"], name, n, "z_mm") * 1e-3 for row, n in zip(rows, linenos)])
    t = np.array([[_cell(row[c], name, n, c) for c in cols] for row, n in zip(rows, linenos)])
    return {"z_m": z, "r_m": r, "residence_s": t}


def load_inverse_table(number: str) -> dict[str, np.ndarray]:
    """Tables 8.2, 8.3 and 8.4: the thesis's inverse-analysis trials.

    Parameters
    ----------
    number : ``"8.2"``, ``"8.3"`` or ``"8.4"``

    Returns
    -------
    dict of str to numpy.ndarray
        ``r0_m`` (trial start radius [m]), ``initial`` and ``optimum`` (n_trials, n_vars)
        design variables in SI (x1 [m/s], the radii [m]), ``initial_F``, ``optimum_F`` [s^2]
        and ``iterations`` (NaN where not printed)
    """
    name = {
        "8.2": "table_8_2_fcb_10s.csv",
        "8.3": "table_8_3_fcb_20s.csv",
        "8.4": "table_8_4_velocity_level6.csv",
    }[number]
    _, rows, linenos = read_data_file(name)
    nx = sum(1 for c in rows[0] if c.startswith("initial_x") and c[9:].isdigit())

    def block(prefix):
        return np.array(
            [
                [
                    _cell(row[f"{prefix}_x{k}"], name, n, f"{prefix}_x{k}") * 1e-3
                    for k in range(1, nx + 1)
                ]
                for row, n in zip(rows, linenos)
            ]
        )

    def col(c, f=1.0):
        return np.array([_cell(row[c], name, n, c) * f for row, n in zip(rows, linenos)])

    return {
        "r0_m": col("r0_mm", 1e-3),
        "initial": block("initial"),
        "optimum": block("optimum"),
        "initial_F": col("initial_F_s2"),
        "optimum_F": col("optimum_F_s2"),
        "iterations": col("iterations"),
    }
