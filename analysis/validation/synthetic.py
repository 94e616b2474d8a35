"""Synthetic experiments from a run's log: markers at any template, and a measurement model.

Every particle's position when the outlet opened and its exit time are in the MCAP, so a
marker template can be applied after the run: the particle nearest each template point (within
one diameter) is that marker, exactly as the simulator seeds its own template. One run thus
serves the standard template, an adaptive one, and any measurement model (SPEC section 7).

The measurement model, each part switchable (:class:`MeasurementModel`):

- ``timing_sd_s``: Gaussian timing error of each recorded exit, clipped at 1 ms (a
  stopwatch's resolution: a residence time is never zero) and at the end of the discharge
  (``end_time_s``: the experimenter stops the watch when the silo is empty, so no exit is
  recorded after it; unclipped, a marker leaving in the last second could be recorded after
  the end, and the FCB methods rightly refuse such a table);
- ``lost_fraction``: markers lost at random (not detected at the outlet: blank), as in the
  full-scale test, which detected 163 of 252;
- ``dead_zone``: what happens to markers still in the silo at the end, ``"blank"`` (never
  recorded, as in the thesis's tables) or ``"end_time"`` (dug out and recorded at the end of
  discharge).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import spatial

from silo_io.experiment import experiment_from_run_summary
from silo_io.residence_table import ResidenceTable, geometry_dict
from silo_io.run_log import RunLog

#: Recorded residence times are at least this [s] (timing noise clipped here, not at 0).
MIN_RECORDED_TIME_S = 1e-3


@dataclass(frozen=True)
class ParticleStarts:
    """Every particle's start and exit (:func:`particle_start_and_exit`).

    Attributes
    ----------
    id : particle ids [-]
    x0_m, z0_m : positions when the outlet opened [m]
    exit_s : exit time since opening [s] (NaN: never left)
    radius_m : radii [m]
    """

    id: np.ndarray
    x0_m: np.ndarray
    z0_m: np.ndarray
    exit_s: np.ndarray
    radius_m: np.ndarray


def particle_start_and_exit(log: RunLog) -> ParticleStarts:
    """Every particle's position when the outlet opened and its exit time, from the first
    /particles frame and /exits.

    Parameters
    ----------
    log : the run's log, read with its first particle frame

    Returns
    -------
    ParticleStarts
    """
    if not log.particles:
        raise ValueError("run log: no /particles frame (read it with particles='first')")
    first = log.particles[0]
    ids = first["id"]
    exit_s = np.full(len(ids), np.nan)
    pos = {int(i): k for k, i in enumerate(ids)}
    for i, t in zip(log.exits["id"], log.exits["t_s"]):
        k = pos.get(int(i))
        if k is not None:
            exit_s[k] = t
    return ParticleStarts(ids, first["x_m"], first["z_m"], exit_s, first["radius_m"])


def synthetic_table(
    log: RunLog, points_z_m, points_offset_m, *, test: str, level_of_z: dict | None = None
) -> ResidenceTable:
    """The residence-time table of markers at template points for one run; the geometry and
    experiment headers are the run's own. A point with no particle within one mean diameter
    gets no marker (left out).

    Parameters
    ----------
    log : the run's log
    points_z_m, points_offset_m : the template: heights and offsets from the outlet axis [m]
    test : the test's name in the table
    level_of_z : height [m, rounded to 1 nm] -> level number (default: 1, 2, ... from the lowest)

    Returns
    -------
    ResidenceTable
    """
    p = particle_start_and_exit(log)
    g = log.geometry
    axis = g["outlet_centre_m"]
    tree = spatial.cKDTree(np.column_stack([p.x0_m, p.z0_m]))
    d_mean = 2 * float(np.mean(p.radius_m))
    z = np.asarray(points_z_m, float)
    off = np.asarray(points_offset_m, float)
    dist, k = tree.query(np.column_stack([off + axis, z]))
    levels = sorted(set(np.round(z, 9)))
    level_of_z = level_of_z or {lv: i + 1 for i, lv in enumerate(levels)}
    rows, used = [], set()
    counter: dict[int, int] = {}
    for zi, oi, di, ki in zip(z, off, dist, k):
        if di > d_mean or ki in used:
            continue
        used.add(int(ki))
        lv = level_of_z[round(zi, 9)]
        counter[lv] = counter.get(lv, 0) + 1
        t = p.exit_s[ki]
        rows.append(
            {
                "test": test,
                "level": lv,
                "z_m": float(zi),
                "offset_m": float(oi),
                "tracer": counter[lv],
                "residence_s": None if not np.isfinite(t) else float(t),
            }
        )
    geom = geometry_dict(
        "planar",
        width_m=g["width_m"],
        height_m=g.get("height_m", 0.0),
        outlet_centre_m=axis,
        outlet_width_m=g["outlet_width_m"],
    )
    exp = experiment_from_run_summary(log.summary, discharge_frames=log.discharge)
    return ResidenceTable.from_rows(
        rows, geometry=geom, meta={"source": f"synthetic {test}"}, experiment=exp
    )


@dataclass(frozen=True)
class MeasurementModel:
    """Errors of a real experiment, applied to a synthetic table (module docstring)."""

    timing_sd_s: float = 0.0
    lost_fraction: float = 0.0
    dead_zone: str = "blank"

    def __post_init__(self):
        if self.timing_sd_s < 0 or not 0 <= self.lost_fraction < 1:
            raise ValueError("measurement: expected timing_sd_s >= 0 and 0 <= lost_fraction < 1")
        if self.dead_zone not in ("blank", "end_time"):
            raise ValueError(
                f"measurement.dead_zone: expected blank or end_time, got {self.dead_zone!r}"
            )

    @property
    def is_perfect(self) -> bool:
        return self.timing_sd_s == 0 and self.lost_fraction == 0 and self.dead_zone == "blank"

    def apply(
        self, table: ResidenceTable, rng: np.random.Generator, end_time_s: float | None = None
    ) -> ResidenceTable:
        """A copy of a table as an experimenter would have recorded it.

        Parameters
        ----------
        table : the exact table
        rng : the random generator (seeded by the run's seed: deterministic)
        end_time_s : the end of discharge [s]: recorded times are clipped to it, and with
            ``dead_zone="end_time"`` the markers left in the silo are recorded at it

        Returns
        -------
        ResidenceTable
        """
        t = table.residence_s.copy()
        left = np.isfinite(t)
        if self.timing_sd_s > 0:
            # clipped at the stopwatch's resolution (a recorded time is never zero) and at the
            # end of the discharge (no exit is recorded after the silo is empty)
            t[left] = np.maximum(
                t[left] + rng.normal(0.0, self.timing_sd_s, left.sum()), MIN_RECORDED_TIME_S
            )
            if end_time_s is not None:
                t[left] = np.minimum(t[left], end_time_s)
        if self.lost_fraction > 0:
            t[rng.random(len(t)) < self.lost_fraction] = np.nan
        if self.dead_zone == "end_time" and end_time_s is not None:
            t[~left] = end_time_s
        rows = [
            {
                "test": a,
                "level": int(b),
                "z_m": float(c),
                "offset_m": float(d),
                "tracer": int(e),
                "ring": None if f < 0 else int(f),
                "residence_s": None if not np.isfinite(x) else float(x),
            }
            for a, b, c, d, e, f, x in zip(
                table.test, table.level, table.z_m, table.offset_m, table.tracer, table.ring, t
            )
        ]
        return ResidenceTable.from_rows(
            rows, geometry=table.geometry, meta=table.meta, experiment=table.experiment
        )
