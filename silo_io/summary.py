"""The run summary: one contract for ``summary.json``, the MCAP ``/truth/summary`` topic and
its ``run_summary`` metadata record (:mod:`silo_io.mcap_contract`).

The simulator (:mod:`dem.simulation`) writes a :class:`RunSummary`; every reader (the run log,
the validation and calibration caches, the analyses) gets one back from
:meth:`RunSummary.from_dict`, which checks each key and names the one that is wrong. The
summary carries :data:`SCHEMA_VERSION`; a summary written before the version existed (no
``schema_version`` key) has the same keys and reads as version 0.

All quantities are SI; NaN (e.g. no dead zone on a side) is ``null`` in JSON.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from silo_io.mcap_contract import jsonable

#: Version of the summary's keys; raise it when a key is added, renamed or changes meaning.
SCHEMA_VERSION = 1


class SummaryError(ValueError):
    """A summary that does not follow this contract (the message names the key)."""


@dataclass(frozen=True)
class ReposeAngles:
    """The dead zones' angles at the end of the discharge [deg] (:func:`dem.truth.repose_angles`).

    Attributes
    ----------
    left_deg, right_deg : toe-to-wall angle of each side's dead zone [deg] (NaN: no dead zone)
    left_fit_deg, right_fit_deg : slope of a straight line fitted to the heap surface [deg]
    left_fit_r2, right_fit_r2 : that fit's R^2 [-]
    mean_deg : mean of the sides' toe-to-wall angles [deg]
    """

    left_deg: float
    right_deg: float
    left_fit_deg: float
    right_fit_deg: float
    left_fit_r2: float
    right_fit_r2: float
    mean_deg: float


@dataclass(frozen=True)
class KinematicB:
    """B(z) regressed from the time-averaged velocity field, per row of the coarse-graining grid
    (:func:`dem.truth.kinematic_constant`); empty when the run had no steady window.

    Attributes
    ----------
    z_m : row heights [m]
    B_m : kinematic constant per row [m] (NaN where the regression does not resolve it)
    stderr_m : its standard error [m]
    cells : cells used per row [-]
    """

    z_m: tuple[float, ...] = ()
    B_m: tuple[float, ...] = ()
    stderr_m: tuple[float, ...] = ()
    cells: tuple[int, ...] = ()


@dataclass(frozen=True)
class RunSummary:
    """What one simulated run measured of itself (``summary.json``).

    Attributes
    ----------
    scenario : scenario name
    seed : random seed of the run
    particles_filled, particles_discharged, particles_remaining : counts [-]
    discharge_time_s : time of the last exit since opening [s]
    simulated_time_s : simulated time of the discharge when it stopped [s]
    discharge_rate_particles_per_s : steady rate over the middle 80 % of the exits [1/s]
    discharge_rate_m2_per_s : the same as solid area per unit depth [m^2/s]
    discharge_rate_r2 : R^2 of the linear exit count over that window [-]
    angle_of_repose_deg : mean dead-zone angle [deg]
    angle_of_repose_target_deg : what the scenario's material is meant to give [deg]
    angle_of_repose : both sides' angles (:class:`ReposeAngles`)
    remaining_area_fraction : solid area left in the silo over the area filled [-]
    fill_height_m : mean surface height of the settled fill [m]
    settle_time_s : simulated settling time [s]
    settle_rms_speed_m_per_s : rms particle speed when settling stopped [m/s]
    settled : that speed was below the scenario's settle speed
    packing_fraction_initial : solid area fraction of the settled fill [-]
    kinematic_B : B(z) of the steady flow (:class:`KinematicB`)
    sim_steps : time steps simulated [-]
    fill_wall_time_s, discharge_wall_time_s, step_wall_time_s : wall time per phase and
        inside the physics step [s]
    wall_time_s : wall time of the whole run [s] (None in the log, which is closed before)
    step_time_fraction : ``step_wall_time_s / wall_time_s`` [-] (None in the log)
    mcap, figure : file names of a repeat's log and figure, set by ``silo run`` (else None)
    schema_version : :data:`SCHEMA_VERSION` of the writer
    """

    scenario: str
    seed: int
    particles_filled: int
    particles_discharged: int
    particles_remaining: int
    discharge_time_s: float
    simulated_time_s: float
    discharge_rate_particles_per_s: float
    discharge_rate_m2_per_s: float
    discharge_rate_r2: float
    angle_of_repose_deg: float
    angle_of_repose_target_deg: float
    angle_of_repose: ReposeAngles
    remaining_area_fraction: float
    fill_height_m: float
    settle_time_s: float
    settle_rms_speed_m_per_s: float
    settled: bool
    packing_fraction_initial: float
    kinematic_B: KinematicB
    sim_steps: int
    fill_wall_time_s: float
    discharge_wall_time_s: float
    step_wall_time_s: float
    wall_time_s: float | None = None
    step_time_fraction: float | None = None
    mcap: str | None = None
    figure: str | None = None
    schema_version: int = SCHEMA_VERSION

    def replace(self, **changes: Any) -> RunSummary:
        """A copy with changes (the summary is immutable).

        Parameters
        ----------
        **changes : field -> new value

        Returns
        -------
        RunSummary
        """
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object (NaN as null), without the optional keys that are unset.

        Returns
        -------
        dict
        """
        d = dataclasses.asdict(self)
        for k in _OPTIONAL:
            if d[k] is None:
                del d[k]
        return jsonable(d)

    def to_json(self, indent: int | None = 1) -> str:
        """:meth:`to_dict` as JSON text.

        Parameters
        ----------
        indent : JSON indentation (None: compact)

        Returns
        -------
        str
        """
        return json.dumps(self.to_dict(), indent=indent) + "\n"

    def write(self, path: str | Path) -> None:
        """Write ``summary.json``.

        Parameters
        ----------
        path : the file
        """
        Path(path).write_text(self.to_json())

    @classmethod
    def read(cls, path: str | Path) -> RunSummary:
        """Read ``summary.json``.

        Parameters
        ----------
        path : the file

        Returns
        -------
        RunSummary

        Raises
        ------
        SummaryError
            naming the file and the key
        """
        return cls.from_dict(_read_json(path), str(path))

    @classmethod
    def from_dict(cls, d: Any, where: str = "summary") -> RunSummary:
        """Check a JSON object against the contract and build the summary (module docstring).

        Parameters
        ----------
        d : the JSON object
        where : its source, in error messages

        Returns
        -------
        RunSummary

        Raises
        ------
        SummaryError
            naming the source and the key
        """
        if not isinstance(d, dict):
            raise SummaryError(f"{where}: expected a JSON object, got {type(d).__name__}")
        version = d.get("schema_version", 0)
        if not isinstance(version, int) or not 0 <= version <= SCHEMA_VERSION:
            raise SummaryError(
                f"{where}: schema_version {version!r}: expected an integer 0-{SCHEMA_VERSION} "
                "(a newer writer?)"
            )
        unknown = sorted(set(d) - set(_FIELDS))
        if unknown:
            raise SummaryError(f"{where}: unknown summary key {unknown[0]!r}")
        values = {"schema_version": version}
        for name, kind in _FIELDS.items():
            if name == "schema_version":
                continue
            if name not in d:
                if name in _OPTIONAL:
                    continue
                raise SummaryError(f"{where}: summary key {name!r} missing (expected {kind})")
            values[name] = _value(d[name], kind, f"{where}: summary key {name!r}")
        return cls(**values)


def _read_json(path: str | Path) -> Any:
    try:
        return json.loads(Path(path).read_text())
    except json.JSONDecodeError as exc:
        raise SummaryError(f"{path}: expected a JSON summary ({exc.msg})") from None


def _value(v: Any, kind: str, where: str) -> Any:
    if kind in ("str", "str | None"):
        if isinstance(v, str) or (v is None and kind.endswith("None")):
            return v
        raise SummaryError(f"{where}: expected a string, got {v!r}")
    if kind == "int":
        if isinstance(v, int) and not isinstance(v, bool):
            return v
        raise SummaryError(f"{where}: expected an integer, got {v!r}")
    if kind == "bool":
        if isinstance(v, bool):
            return v
        raise SummaryError(f"{where}: expected true or false, got {v!r}")
    if kind in ("float", "float | None"):
        return _float(v, where, optional=kind.endswith("None"))
    if kind == "ReposeAngles":
        return _record(ReposeAngles, v, where, lambda x, w: _float(x, w))
    if kind == "KinematicB":
        return _record(KinematicB, v, where, _floats)
    raise AssertionError(kind)  # pragma: no cover


def _float(v: Any, where: str, optional: bool = False) -> float | None:
    if v is None:
        return None if optional else math.nan
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    raise SummaryError(f"{where}: expected a number or null, got {v!r}")


def _floats(v: Any, where: str) -> tuple:
    if not isinstance(v, list):
        raise SummaryError(f"{where}: expected a list of numbers, got {v!r}")
    return tuple(_float(x, where) for x in v)


def _record(cls, v: Any, where: str, parse) -> Any:
    names = [f.name for f in dataclasses.fields(cls)]
    if not isinstance(v, dict) or set(v) != set(names):
        raise SummaryError(f"{where}: expected an object with the keys {', '.join(names)}")
    out = {k: parse(v[k], f"{where}.{k}") for k in names}
    if cls is KinematicB:
        out["cells"] = tuple(int(c) for c in out["cells"])
    return cls(**out)


_FIELDS = {f.name: str(f.type) for f in dataclasses.fields(RunSummary)}
_OPTIONAL = ("wall_time_s", "step_time_fraction", "mcap", "figure")


#: the headline numbers ``silo run``'s summary averages over repeats (finite values only)
MEAN_KEYS = (
    "particles_filled",
    "particles_discharged",
    "particles_remaining",
    "discharge_time_s",
    "discharge_rate_particles_per_s",
    "discharge_rate_m2_per_s",
    "angle_of_repose_deg",
    "wall_time_s",
    "sim_steps",
)
_COUNTS = ("particles_filled", "particles_discharged", "particles_remaining", "sim_steps")


@dataclass(frozen=True)
class RepeatsSummary:
    """``silo run``'s ``summary.json``: the repeats of one scenario (seeds ``seed0 ...``).

    In JSON the top level also holds the mean over repeats of each of :data:`MEAN_KEYS` (NaN
    when no repeat has a finite value; the counts themselves, as integers, for one run); they
    are computed from the repeats, on writing and on reading.

    Attributes
    ----------
    scenario : scenario name
    repeats : every run's :class:`RunSummary`, in seed order
    schema_version : :data:`SCHEMA_VERSION` of the writer
    """

    scenario: str
    repeats: tuple[RunSummary, ...]
    schema_version: int = SCHEMA_VERSION

    @property
    def seeds(self) -> tuple[int, ...]:
        return tuple(r.seed for r in self.repeats)

    def mean(self, key: str) -> float:
        """Mean over the repeats of a :data:`MEAN_KEYS` number (finite values only).

        Parameters
        ----------
        key : the summary key

        Returns
        -------
        float
            in the key's unit; NaN when no repeat has a finite value
        """
        v = [getattr(r, key) for r in self.repeats]
        v = [float(x) for x in v if x is not None and math.isfinite(x)]
        return sum(v) / len(v) if v else math.nan

    def to_dict(self) -> dict[str, Any]:
        """The JSON object: the means of :data:`MEAN_KEYS`, the counts of a single repeat, and every
        repeat's summary.

        Returns
        -------
        dict
        """
        top: dict[str, Any] = {"schema_version": self.schema_version}
        top |= {k: self.mean(k) for k in MEAN_KEYS}
        if len(self.repeats) == 1:
            top |= {k: int(getattr(self.repeats[0], k)) for k in _COUNTS}
        top |= {"scenario": self.scenario, "seeds": list(self.seeds)}
        top["repeats"] = [r.to_dict() for r in self.repeats]
        return jsonable(top)

    def write(self, path: str | Path) -> None:
        """Write the summary of repeats as JSON.

        Parameters
        ----------
        path : the file
        """
        Path(path).write_text(json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def read(cls, path: str | Path) -> RepeatsSummary:
        """Read a summary of repeats.

        Parameters
        ----------
        path : the file

        Returns
        -------
        RepeatsSummary

        Raises
        ------
        SummaryError
            naming the file and the key
        """
        d = _read_json(path)
        if not isinstance(d, dict) or not isinstance(d.get("repeats"), list) or not d["repeats"]:
            raise SummaryError(f"{path}: summary key 'repeats': expected a list of run summaries")
        runs = tuple(
            RunSummary.from_dict(r, f"{path}: repeats[{i}]") for i, r in enumerate(d["repeats"])
        )
        return cls(str(d.get("scenario", runs[0].scenario)), runs)
