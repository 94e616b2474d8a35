"""The experiment header: what an experimenter records beside the residence times (the fill
height, the bulk discharge rate and time, the angle of repose, the discharge record), the
``# experiment: {json}`` line of a residence-time table (:mod:`silo_io.residence_table`).

A contract: the simulator writes it from a run's summary
(:func:`experiment_from_run_summary`), the thesis loaders from the thesis's tables, and the
models read it (:func:`analysis.models.kinematic_fit.model_inputs`). All values SI; a
planar silo's volumes and rates are per metre of depth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from silo_io.summary import RunSummary

#: keys of the experiment header, and what each holds
EXPERIMENT_KEYS = {
    "fill_height_m": "height of the level fill before discharge [m]",
    "discharge_rate_m3_s": "mean volumetric discharge rate of the bulk at rest packing [m^3/s]; "
    "planar: per metre of depth [m^2/s]",
    "discharge_time_s": "time from opening the outlet to the end of discharge [s]",
    "angle_of_repose_deg": "angle of the top surface / dead zone [deg]",
    "discharge_record": 'the discharge record, ``{"t_s": [...], "volume_m3": [...]}``: bulk '
    "volume at rest packing discharged by each time since opening [m^3; "
    "planar m^2 per metre of depth], non-decreasing (a load cell's record); "
    "see :func:`discharge_record`",
}
#: at most this many samples of a discharge record are kept in a header (evenly thinned)
RECORD_MAX_POINTS = 201


@dataclass(frozen=True)
class DischargeRecord:
    """A load cell's discharge record (:func:`discharge_record` validates and thins one).

    Attributes
    ----------
    t_s : times since opening the outlet [s], strictly increasing
    volume_m3 : bulk volume at rest packing discharged by then [m^3; planar m^2 per metre of
        depth], non-decreasing
    """

    t_s: tuple[float, ...]
    volume_m3: tuple[float, ...]

    def to_dict(self) -> dict[str, list[float]]:
        """The record's JSON form.

        Returns
        -------
        dict
            ``t_s`` [s] and ``volume_m3`` [m^3; planar m^2 per metre] lists
        """
        return {"t_s": list(self.t_s), "volume_m3": list(self.volume_m3)}


@dataclass(frozen=True)
class Experiment:
    """The experiment header of a table: what was measured beside the residence times. Every
    field is optional (None: not recorded); see :data:`EXPERIMENT_KEYS` for what each holds.

    Attributes
    ----------
    fill_height_m : height of the level fill before discharge [m]
    discharge_rate_m3_s : mean volumetric rate at rest packing [m^3/s; planar m^2/s per metre]
    discharge_time_s : time from opening the outlet to the end of discharge [s]
    angle_of_repose_deg : angle of the top surface / dead zone [deg]
    discharge_record : :class:`DischargeRecord` (a mapping with ``t_s`` and ``volume_m3`` is
        validated into one)

    A number that is not finite and >= 0 is a ``ValueError`` naming the key.
    """

    fill_height_m: float | None = None
    discharge_rate_m3_s: float | None = None
    discharge_time_s: float | None = None
    angle_of_repose_deg: float | None = None
    discharge_record: DischargeRecord | None = None

    def __post_init__(self):
        for k in _NUMBER_KEYS:
            v = getattr(self, k)
            if v is None:
                continue
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not math.isfinite(v)
                or v < 0
            ):
                raise ValueError(f"experiment {k}: expected a finite number >= 0, got {v!r}")
            object.__setattr__(self, k, float(v))
        rec = self.discharge_record
        if rec is not None and not isinstance(rec, DischargeRecord):
            if not isinstance(rec, dict) or set(rec) != {"t_s", "volume_m3"}:
                raise ValueError(
                    "experiment discharge_record: expected an object with the keys "
                    "t_s and volume_m3"
                )
            object.__setattr__(self, "discharge_record", discharge_record(**rec))

    def __bool__(self) -> bool:
        """True when anything was recorded."""
        return any(getattr(self, k) is not None for k in EXPERIMENT_KEYS)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of the header: the recorded keys only.

        Returns
        -------
        dict
        """
        out: dict[str, Any] = {k: getattr(self, k) for k in _NUMBER_KEYS}
        if self.discharge_record is not None:
            out["discharge_record"] = self.discharge_record.to_dict()
        return {k: v for k, v in out.items() if v is not None}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Experiment:
        """The header from its JSON form.

        Parameters
        ----------
        values : :meth:`to_dict`'s output

        Returns
        -------
        Experiment

        Raises
        ------
        ValueError
            for a key outside :data:`EXPERIMENT_KEYS` or a value of the wrong kind (the
            table reader turns it into a :class:`TableError` naming the file)
        """
        if not isinstance(values, dict):
            raise ValueError(f"experiment: expected a JSON object, got {type(values).__name__}")
        for k in values:
            if k not in EXPERIMENT_KEYS:
                raise ValueError(
                    f"experiment key {k!r}: expected one of {', '.join(EXPERIMENT_KEYS)}"
                )
        return cls(**values)


_NUMBER_KEYS = ("fill_height_m", "discharge_rate_m3_s", "discharge_time_s", "angle_of_repose_deg")


def discharge_record(t_s, volume_m3, max_points: int = RECORD_MAX_POINTS) -> DischargeRecord:
    """A validated discharge record. Longer records are thinned evenly to ``max_points`` samples
    (first and last kept): a frame-rate log of a long run would otherwise swell the header.

    Parameters
    ----------
    t_s : times since opening [s], strictly increasing and >= 0
    volume_m3 : the bulk volume discharged by then [m^3; planar m^2 per metre],
        non-decreasing and >= 0; at least two samples of each
    max_points : the most samples kept

    Returns
    -------
    DischargeRecord
    """
    try:
        t = np.asarray(t_s, float)
        v = np.asarray(volume_m3, float)
    except (TypeError, ValueError):
        raise ValueError("experiment discharge_record: expected lists of numbers") from None
    if t.ndim != 1 or t.shape != v.shape or len(t) < 2:
        raise ValueError(
            "experiment discharge_record: expected t_s and volume_m3 of equal "
            f"length >= 2, got {t.shape} and {v.shape}"
        )
    bad = ~(np.isfinite(t) & np.isfinite(v)) | (t < 0) | (v < 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(
            f"experiment discharge_record sample {i}: expected finite t_s and "
            f"volume_m3 >= 0, got {t[i]!r}, {v[i]!r}"
        )
    if np.any(np.diff(t) <= 0) or np.any(np.diff(v) < 0):
        i = int(np.argmax((np.diff(t) <= 0) | (np.diff(v) < 0))) + 1
        raise ValueError(
            f"experiment discharge_record sample {i}: expected t_s increasing and "
            "volume_m3 non-decreasing"
        )
    if len(t) > max_points:
        keep = np.unique(np.round(np.linspace(0, len(t) - 1, max_points)).astype(int))
        t, v = t[keep], v[keep]
    # times to the nanosecond: frame times are sums of steps (0.35000000000000003)
    return DischargeRecord(tuple(round(float(x), 9) for x in t), tuple(float(x) for x in v))


def experiment_from_run_summary(
    summary: RunSummary | None,
    packing_fraction_default: float = 0.89,
    discharge_frames: list[dict] | None = None,
) -> Experiment:
    """The experiment header of a synthetic experiment from a run's summary: fill height, the bulk
    discharge rate (solid area rate over the fill's packing fraction: the rate at rest packing,
    as a surface survey gives it), the discharge time and the dead zone's angle; and the
    discharge record up to the last exit, in bulk volume at the same packing. Used by the
    simulator and by every synthetic table built from its log.

    Parameters
    ----------
    summary : the run's summary (None, a run that did not finish: the record alone)
    packing_fraction_default : the packing used when the summary gives none [-]
    discharge_frames : the log's ``/truth/discharge`` messages (``t_s`` [s],
        ``discharged_area_m2`` [m^2])

    Returns
    -------
    Experiment
    """
    values = {}
    phi = packing_fraction_default
    if summary is not None:
        if math.isfinite(summary.packing_fraction_initial) and summary.packing_fraction_initial:
            phi = summary.packing_fraction_initial
        values = {
            "fill_height_m": summary.fill_height_m,
            "discharge_rate_m3_s": summary.discharge_rate_m2_per_s / phi,
            "discharge_time_s": summary.discharge_time_s,
            "angle_of_repose_deg": summary.angle_of_repose_deg,
        }
    values = {k: v for k, v in values.items() if v is not None and math.isfinite(v)}
    if discharge_frames:
        t = np.array([f["t_s"] for f in discharge_frames], float)
        a = np.maximum.accumulate(
            np.array([f["discharged_area_m2"] for f in discharge_frames], float)
        )
        end = values.get("discharge_time_s", t[-1])
        # up to the first frame at or after the last exit (the rest is the run-out wait)
        n = int(np.searchsorted(t, end, side="left")) + 1
        if n >= 2:
            values["discharge_record"] = discharge_record(t[:n], a[:n] / phi)
    return Experiment(**values)
