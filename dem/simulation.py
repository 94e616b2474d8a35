"""The planar silo simulation: fill, settle, seed tracers, discharge, log the truth.

``Simulation(scenario).run(out_path)`` copies the scenario, builds the pymunk space lazily
and writes one MCAP log (contract: :mod:`silo_io.mcap_contract`). It is deterministic for a
given scenario and seed on one machine: one ``numpy.random.Generator`` seeded from the
scenario draws every random number, bodies are added in a fixed order, and pymunk is run
single-threaded.

Per step, one ``pymunk.batch`` read gives ids, positions, velocities and spins of all
bodies; rolling resistance, angular damping, exit detection and the feeder all work on
those numpy arrays (a Python loop over bodies costs about twice a step, SPEC section 5).
"""

from __future__ import annotations

import dataclasses
import math
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pymunk
from scipy.spatial import cKDTree

from silo_io import fcb_definitions
from silo_io import mcap_contract as C
from silo_io.experiment import experiment_from_run_summary
from silo_io.residence_table import ResidenceTable, geometry_dict
from silo_io.run_log import RunLogWriter
from silo_io.scenario import PACKING_FRACTION_ESTIMATE, Scenario
from silo_io.summary import KinematicB, RunSummary

from . import truth, truth_sweep
from .bodies import Bodies, damp_spin
from .cohesion import Cohesion
from .fill import fill_and_settle
from .progress import Progress
from .space import (
    FrontBackFriction,
    add_particle_constraints,
    add_particles,
    add_walls,
    new_space,
    particle_areas,
    wall_segments,
)


@dataclass
class RunResult:
    """What one run produced.

    Attributes
    ----------
    summary : :class:`silo_io.summary.RunSummary`, what ``summary.json`` holds
    table : ResidenceTable of the template tracers
    exit_t_s, exit_id : every particle that left: exit time [s] since opening, particle id
    x0_m, z0_m : (N,) every particle's position when the outlet opened [m]
    """

    summary: RunSummary
    table: ResidenceTable
    exit_t_s: np.ndarray
    exit_id: np.ndarray
    x0_m: np.ndarray
    z0_m: np.ndarray


@dataclass
class _DischargeState:
    """What the discharge carries from step to step and frame to frame (arrays by particle
    index): the log, the truth grid, the settled positions [m], areas [m^2], exit times [s]
    (NaN until a particle leaves), and what the frames accumulate."""

    log: RunLogWriter
    grid: truth.CellGrid
    x0_m: np.ndarray
    z0_m: np.ndarray
    areas_m2: np.ndarray
    fill_height_m: float
    tracer_of: dict
    t_s: float = 0.0
    discharged_area_m2: float = 0.0
    phi0: float | None = None  #: packing fraction of the settled bed (first frame)
    mean_fields: list = field(default_factory=list)  #: per frame: vx, vz, packing fraction
    frame_discharged: list = field(default_factory=list)  #: per frame: the discharge record
    pending: list = field(default_factory=list)  #: exits not yet logged

    def __post_init__(self):
        self.exit_t_s = np.full(len(self.x0_m), np.nan)
        self.r_eq_m = np.sqrt(self.areas_m2 / np.pi)  # area-equivalent radii [m]
        self.moved = truth_sweep.MovedWindows(self.x0_m, self.z0_m, fcb_definitions.WINDOWS_S)

    @property
    def n(self) -> int:
        return len(self.x0_m)

    def record_exits(self, gone: np.ndarray) -> None:
        """Particles ``gone`` (sorted indices) left at ``t_s``."""
        self.exit_t_s[gone] = self.t_s
        self.discharged_area_m2 += float(self.areas_m2[gone].sum())
        self.pending.append(gone)

    def log_exits(self) -> None:
        """One /exits message for the exits since the last frame (flushed with the frame)."""
        if not self.pending:
            return
        ids = np.concatenate(self.pending)
        self.log.write_json(
            C.TOPIC_EXITS,
            float(self.exit_t_s[ids].max()),
            {
                "t_s": self.exit_t_s[ids],
                "id": ids,
                "x0_m": self.x0_m[ids],
                "z0_m": self.z0_m[ids],
                "tracer": [self.tracer_of.get(int(i), "") for i in ids],
            },
        )
        self.pending.clear()


class Simulation:
    """One run of a scenario.

    Parameters
    ----------
    scenario : the validated scenario (copied; later changes to the caller's object do not
        reach the run)
    progress : show a progress bar (simulated time, particles left, ETA) on stderr
    status_path : also keep a small JSON of the progress there, rewritten once a second (how
        a run on a Dask worker reports to ``silo validate``)
    """

    def __init__(
        self,
        scenario: Scenario,
        progress: bool = True,
        on_frame: Callable[[float, int], None] | None = None,
        status_path: str | Path | None = None,
    ):
        self.scenario = dataclasses.replace(scenario)
        self.progress = progress
        self.on_frame = on_frame
        self.status_path = status_path
        self.timing = {"step_s": 0.0, "fill_s": 0.0, "discharge_s": 0.0, "steps": 0}

    # ------------------------------------------------------------------ filling

    def _fill(self, rng: np.random.Generator, progress: Progress) -> tuple[np.ndarray, np.ndarray]:
        """Fill and settle (:func:`dem.fill.fill_and_settle`); return settled positions (N, 2)
        and radii (N,)."""
        bed = fill_and_settle(self.scenario, rng, progress, self.timing, self._damp_spin)
        self.settle_time_s = bed.settle_time_s
        self.settle_rms_m_per_s = bed.settle_rms_m_per_s
        return bed.positions_m, bed.radii_m

    def _damp_spin(self, handle: Bodies, rec: np.ndarray) -> None:
        """Angular damping on every body (:func:`dem.bodies.damp_spin`)."""
        damp_spin(self.scenario, handle, rec)

    # ------------------------------------------------------------------ tracers

    def _seed_tracers(self, settled: np.ndarray, radii: np.ndarray) -> list[dict]:
        """The particle nearest each template point becomes that tracer (if within a diameter)."""
        s = self.scenario
        tree = cKDTree(settled)
        taken: set[int] = set()
        out = []
        for tr in s.tracers.tracers(s.geometry):
            dist, cand = tree.query((tr.x_m, tr.z_m), k=6)
            pick = next((int(c) for d_, c in zip(dist, cand) if int(c) not in taken), None)
            ok = (
                pick is not None
                and float(np.hypot(*(settled[pick] - (tr.x_m, tr.z_m))))
                <= s.material.max_diameter_m
            )
            rec = {
                "label": tr.label,
                "level": tr.level,
                "tracer": tr.number,
                "ring": tr.ring,
                "z_m": tr.z_m,
                "x_m": tr.x_m,
                "offset_m": tr.x_m - s.geometry.outlet_centre_m,
                "id": pick if ok else None,
                "x0_m": float(settled[pick, 0]) if ok else None,
                "z0_m": float(settled[pick, 1]) if ok else None,
            }
            if ok:
                taken.add(pick)
            out.append(rec)
        return out

    # ------------------------------------------------------------------ discharge

    def run(self, out_path, scenario_text: str | None = None) -> RunResult:
        """Fill, settle, discharge and log.

        The result's summary is a :class:`silo_io.summary.RunSummary` (its attributes say what each
        number is); the log holds it without ``wall_time_s`` and ``step_time_fraction``, which are
        known only once the log is closed.

        Parameters
        ----------
        out_path : the MCAP file to write (the callers, ``silo run`` and the validation cache,
            give a fresh path: :mod:`silo.outdir`)
        scenario_text : the scenario's TOML as given, stored in the log beside the resolved one

        Returns
        -------
        RunResult
        """
        s = self.scenario
        wall0 = time.perf_counter()
        rng = np.random.default_rng(s.numerics.seed)
        with (
            RunLogWriter(out_path) as log,
            Progress(self.progress, s.name, self.status_path) as progress,
        ):
            log.metadata(
                C.METADATA_SCENARIO,
                {
                    "scenario_json": s.to_json(),
                    "seed": str(s.numerics.seed),
                    "versions": _versions(),
                    "contract": C.CONTRACT_VERSION,
                },
            )
            if scenario_text is not None:
                log.attachment(C.ATTACHMENT_SCENARIO, "application/toml", scenario_text.encode())
            t_fill = time.perf_counter()
            settled, radii = self._fill(rng, progress)
            self.timing["fill_s"] = time.perf_counter() - t_fill
            result = self._discharge(log, progress, settled, radii)
        wall = time.perf_counter() - wall0
        summary = result.summary.replace(
            wall_time_s=wall, step_time_fraction=self.timing["step_s"] / wall
        )
        return dataclasses.replace(result, summary=summary)

    def _discharge(
        self, log: RunLogWriter, progress: Progress, settled: np.ndarray, radii: np.ndarray
    ) -> RunResult:
        s = self.scenario
        d, dt = s.discharge, s.numerics.time_step_s
        st, space, handle, fb, tracers = self._open_discharge(log, settled, radii)
        cohesion = Cohesion(s.material, space)
        frame_every = max(1, int(round(1.0 / (s.logging.frame_rate_hz * dt))))
        expected_out = max(1, st.n - _dead_zone_estimate(s, st.fill_height_m))
        feeder_done = 0.0
        step = 0
        last_exit = 0.0
        t_loop = time.perf_counter()
        idx, rec = handle.read()
        stale = False  # rec predates the last removal
        while True:
            if step % frame_every == 0:
                if stale:
                    idx, rec = handle.read()
                    stale = False
                st.log_exits()
                live = idx >= 0
                fb.update(idx[live], rec[live, 0], rec[live, 1])
                self._frame(st, idx, rec)
                left = int(handle.alive.sum())
                progress.discharge(st.t_s, left, st.n - left, expected_out)
                if self.on_frame is not None:
                    self.on_frame(st.t_s, st.n - left)
            t = st.t_s
            if (
                t >= d.time_limit_s
                or not handle.alive.any()
                or (t - last_exit >= d.stop_after_no_exit_s and t >= d.stop_after_no_exit_s)
            ):
                break
            if cohesion.on:
                if stale:
                    idx, rec = handle.read()
                    stale = False
                cohesion.apply(handle.particles_of, idx, handle.alive)
            t0 = time.perf_counter()
            space.step(dt)
            self.timing["step_s"] += time.perf_counter() - t0
            self.timing["steps"] += 1
            step += 1
            st.t_s = t = step * dt
            idx, rec = handle.read()
            self._damp_spin(handle, rec)
            live = idx >= 0
            if d.feeder is None:
                gone = idx[live & (rec[:, 1] < 0.0)]
            else:
                # the feeder rate is bulk area; solid area = bulk x packing fraction
                feeder_done += d.feeder.rate_at(t) * dt * (st.phi0 or PACKING_FRACTION_ESTIMATE)
                gone = self._feed(idx, rec, feeder_done - st.discharged_area_m2, st.areas_m2)
            if len(gone):
                gone = np.sort(gone)
                st.record_exits(gone)
                handle.remove(gone)
                last_exit = t
                stale = True
        st.log_exits()
        self.timing["discharge_s"] = time.perf_counter() - t_loop
        if stale:
            idx, rec = handle.read()
        summary = self._finish(st, idx, rec)
        table = _table(s, tracers, st.exit_t_s, summary, st.frame_discharged)
        out = np.isfinite(st.exit_t_s)
        order = np.argsort(st.exit_t_s[out], kind="stable")
        return RunResult(
            summary, table, st.exit_t_s[out][order], np.nonzero(out)[0][order], st.x0_m, st.z0_m
        )

    def _open_discharge(self, log: RunLogWriter, settled: np.ndarray, radii: np.ndarray):
        """Log the geometry and tracers, rebuild the space from the settled bed; returns
        (state, space, bodies handle, front/back friction, tracers)."""
        s = self.scenario
        g, m, d = s.geometry, s.material, s.discharge
        areas = particle_areas(m, radii)
        fill_height = float(np.percentile(settled[:, 1] + radii, 99))
        top = max(g.height_m, fill_height + 2 * m.max_diameter_m)
        segs = wall_segments(g, g.height_m)
        log.write_json(
            C.TOPIC_GEOMETRY,
            0.0,
            {
                "width_m": g.width_m,
                "height_m": g.height_m,
                "outlet_left_m": g.outlet_left_m,
                "outlet_right_m": g.outlet_right_m,
                "outlet_centre_m": g.outlet_centre_m,
                "outlet_width_m": g.outlet_width_m,
                "segments_m": segs,
                "hopper_half_angle_deg": g.hopper.half_angle_deg if g.hopper else None,
            },
        )
        log.write(C.TOPIC_SCENE, 0.0, C.encode_scene(segs))

        # Rebuild the space from the settled bed (faster than the one that ran the fill).
        space = new_space(s, len(radii))
        add_walls(space, g, m, top, with_gate=d.feeder is not None)  # the gate stays for a feeder
        bodies = add_particles(space, m, settled, radii)
        joints = add_particle_constraints(space, m, bodies, radii)
        fb = FrontBackFriction(m, joints, np.array([b.mass for b in bodies]), radii, g.width_m)
        handle = Bodies(space, bodies)

        tracers = self._seed_tracers(settled, radii)
        log.write_json(C.TOPIC_TRACERS, 0.0, {"tracers": tracers})
        st = _DischargeState(
            log=log,
            grid=truth.CellGrid(g.width_m, top, s.cell_m),
            x0_m=settled[:, 0].copy(),
            z0_m=settled[:, 1].copy(),
            areas_m2=areas,
            fill_height_m=fill_height,
            tracer_of={tr["id"]: tr["label"] for tr in tracers if tr["id"] is not None},
        )
        return st, space, handle, fb, tracers

    def _feed(self, idx, rec, owed_m2: float, areas: np.ndarray) -> np.ndarray:
        """Controlled discharge: take the lowest particles resting on the gate while the solid
        area owed to the feeder's cumulative target covers at least half of each.

        Counting area rather than particles keeps the rate right although the lowest particles
        on the gate are the smaller ones (their centres sit lower).
        """
        if owed_m2 <= 0:
            return np.array([], dtype=np.int64)
        g, m = self.scenario.geometry, self.scenario.material
        live = idx >= 0
        zone = (
            live
            & (rec[:, 0] > g.outlet_left_m)
            & (rec[:, 0] < g.outlet_right_m)
            & (rec[:, 1] < 1.5 * m.max_diameter_m)
        )
        cand = idx[np.nonzero(zone)[0][np.argsort(rec[zone, 1], kind="stable")]]
        if len(cand) == 0:
            return np.array([], dtype=np.int64)
        # take particle k while the area before it plus half of it is still owed
        before = np.concatenate([[0.0], np.cumsum(areas[cand])[:-1]])
        return cand[before + areas[cand] / 2 <= owed_m2]

    def _frame(self, st: _DischargeState, idx: np.ndarray, rec: np.ndarray) -> None:
        """Log one frame of the ground truth (particles, fields, FCB, surface, dilation,
        discharge record) and keep its means for B(z)."""
        log, grid, t, r_eq = st.log, st.grid, st.t_s, st.r_eq_m
        x0, z0, exit_t = st.x0_m, st.z0_m, st.exit_t_s
        s = self.scenario
        g, m = s.geometry, s.material
        live = idx >= 0
        p = idx[live]
        x, z, vx, vz = rec[live, 0], rec[live, 1], rec[live, 2], rec[live, 3]
        if s.logging.particles:
            log.write(C.TOPIC_PARTICLES, t, C.encode_particles(t, x, z, vx, vz, r_eq[p], p))
        displaced = np.hypot(x - x0[p], z - z0[p]) > m.diameter_m
        fields = truth.coarse_grain(grid, x, z, vx, vz, r_eq[p], displaced)
        if st.phi0 is None:
            st.phi0 = truth.initial_packing_fraction(fields)
        phi0 = st.phi0
        st.mean_fields.append(
            {"vx": fields.vx, "vz": fields.vz, "packing_fraction": fields.packing_fraction}
        )
        n_out = int(np.isfinite(exit_t).sum())
        st.frame_discharged.append(
            {"t_s": t, "discharged": n_out, "discharged_area_m2": st.discharged_area_m2}
        )
        if s.logging.fields:
            log.write(C.TOPIC_FIELDS, t, C.encode_fields(t, 0.0, 0.0, grid.cell_x, fields.grids()))
        fcb = truth.fcb_truth(grid, fields, g.outlet_centre_m, m.diameter_m)
        moved = st.moved.share(grid, t, p, x, z, m.diameter_m)
        recent = st.frame_discharged[-(int(s.logging.frame_rate_hz) + 2) :]  # the last second
        mean_w = truth_sweep.mean_downward_speed(
            [f["t_s"] for f in recent], [f["discharged_area_m2"] for f in recent], phi0, g.width_m
        )
        sweep = truth_sweep.fcb_sweep(grid, fields, g.outlet_centre_m, m.diameter_m, moved, mean_w)
        log.write_json(
            C.TOPIC_FCB,
            t,
            {
                "t_s": t,
                "z_m": grid.z_centres,
                "definitions": fcb.to_dict(),
                "sweep": {k: dataclasses.asdict(b) for k, b in sweep.items()},
            },
        )
        xs, zs = truth.surface_profile(x, z, r_eq[p], g.width_m, m.diameter_m)
        log.write_json(C.TOPIC_SURFACE, t, {"t_s": t, "x_m": xs, "z_m": zs})
        dil = truth.dilation(fields, phi0, m.diameter_m)
        log.write_json(C.TOPIC_DILATION, t, {"t_s": t, **dataclasses.asdict(dil)})
        ke = 0.5 * float(np.sum(m.density_kg_m3 * np.pi * r_eq[p] ** 2 * (vx**2 + vz**2)))
        log.write_json(
            C.TOPIC_DISCHARGE,
            t,
            {
                "t_s": t,
                "filled": len(x0),
                "discharged": n_out,
                "remaining": int(live.sum()),
                "discharged_area_m2": st.discharged_area_m2,
                "kinetic_energy_j_per_m": ke,
            },
        )
        log.flush()

    def _finish(self, st: _DischargeState, idx: np.ndarray, rec: np.ndarray) -> dict:
        """The run's summary (logged as /summary and as metadata) from its final state."""
        log, grid, t, r_eq, exit_t = st.log, st.grid, st.t_s, st.r_eq_m, st.exit_t_s
        areas, fill_height, phi0, n = st.areas_m2, st.fill_height_m, st.phi0, st.n
        mean_fields, frame_discharged = st.mean_fields, st.frame_discharged
        s = self.scenario
        g, m = s.geometry, s.material
        live = idx >= 0
        p = idx[live]
        xs, zs = truth.surface_profile(rec[live, 0], rec[live, 1], r_eq[p], g.width_m, m.diameter_m)
        repose = truth.repose_angles(
            xs, zs, g.outlet_left_m, g.outlet_right_m, g.width_m, m.diameter_m
        )
        out_t = exit_t[np.isfinite(exit_t)]
        rate = truth.discharge_rate(out_t)
        n_out = len(out_t)
        # B(z) from the velocity field averaged over the steady part (10-80 % of the exits).
        fd = np.array([f["discharged"] for f in frame_discharged])
        steady = (fd >= 0.1 * n_out) & (fd <= 0.8 * n_out)
        kin = KinematicB()
        if steady.sum() >= 2:
            sel = [mean_fields[i] for i in np.nonzero(steady)[0]]
            pf = np.mean([f["packing_fraction"] for f in sel], axis=0)
            w_ = np.array([f["packing_fraction"] for f in sel])
            with np.errstate(invalid="ignore"):
                vxm = np.nansum([f["vx"] * f["packing_fraction"] for f in sel], axis=0) / w_.sum(0)
                vzm = np.nansum([f["vz"] * f["packing_fraction"] for f in sel], axis=0) / w_.sum(0)
            prof = truth.kinematic_constant(grid, vxm, vzm, pf, m.diameter_m)
            kin = KinematicB(
                **{k: tuple(np.asarray(v).tolist()) for k, v in dataclasses.asdict(prof).items()}
            )
        mean_area = float(np.mean(areas))
        summary = RunSummary(
            scenario=s.name,
            seed=s.numerics.seed,
            particles_filled=n,
            particles_discharged=n_out,
            particles_remaining=int(live.sum()),
            discharge_time_s=float(out_t.max()) if n_out else 0.0,
            simulated_time_s=t,
            discharge_rate_particles_per_s=rate.rate_per_s,
            discharge_rate_m2_per_s=rate.rate_per_s * mean_area,
            discharge_rate_r2=rate.r2,
            angle_of_repose_deg=repose.mean_deg,
            angle_of_repose_target_deg=m.angle_of_repose_target_deg,
            angle_of_repose=repose,
            remaining_area_fraction=float(areas[p].sum() / areas.sum()),
            fill_height_m=fill_height,
            settle_time_s=self.settle_time_s,
            settle_rms_speed_m_per_s=self.settle_rms_m_per_s,
            settled=bool(self.settle_rms_m_per_s < s.filling.settle_speed_m_per_s),
            packing_fraction_initial=phi0,
            kinematic_B=kin,
            sim_steps=self.timing["steps"],
            fill_wall_time_s=self.timing["fill_s"],
            discharge_wall_time_s=self.timing["discharge_s"],
            step_wall_time_s=self.timing["step_s"],
        )
        log.write_json(C.TOPIC_SUMMARY, t, summary.to_dict())
        log.metadata(C.METADATA_SUMMARY, {"summary_json": summary.to_json(indent=None)})
        return summary


def _dead_zone_estimate(s: Scenario, fill_height: float) -> int:
    """Particles expected to stay in a flat-bottomed silo: repose-angle triangles at each wall."""
    g, m = s.geometry, s.material
    if g.hopper is not None or s.discharge.feeder is not None:
        return 0
    tb = math.tan(math.radians(m.angle_of_repose_target_deg))
    area = 0.0
    for run in (g.outlet_left_m, g.width_m - g.outlet_right_m):
        if run * tb <= fill_height:
            area += run * run * tb / 2  # a full triangle against the wall
        else:
            area += run * fill_height - fill_height**2 / (2 * tb)  # cut off by the surface
    return int(area * PACKING_FRACTION_ESTIMATE / m.mean_area_m2)


def _table(
    s: Scenario, tracers: list[dict], exit_t: np.ndarray, summary: RunSummary, frames: list[dict]
) -> ResidenceTable:
    """The synthetic experiment's residence times, with what an experimenter records beside
    them: fill height, the bulk discharge rate (solid area rate over the fill's packing
    fraction: the rate at rest packing, as a surface survey would give it), the discharge time
    and the dead zone's angle, and the discharge record (``frames``: per-frame exits)."""
    g = s.geometry
    test = f"{s.name}-seed{s.numerics.seed}"
    rows = [
        {
            "test": test,
            "level": tr["level"],
            "z_m": tr["z_m"],
            "offset_m": tr["offset_m"],
            "tracer": tr["tracer"],
            "ring": tr["ring"],
            "residence_s": None
            if tr["id"] is None or not np.isfinite(exit_t[tr["id"]])
            else float(exit_t[tr["id"]]),
        }
        for tr in tracers
    ]
    geom = geometry_dict(
        "planar",
        width_m=g.width_m,
        height_m=g.height_m,
        outlet_centre_m=g.outlet_centre_m,
        outlet_width_m=g.outlet_width_m,
    )
    exp = experiment_from_run_summary(summary, PACKING_FRACTION_ESTIMATE, frames)
    return ResidenceTable.from_rows(
        rows, geometry=geom, meta={"source": f"silo run {s.name}"}, experiment=exp
    )


def _versions() -> str:
    import json

    import numpy
    import scipy

    return json.dumps(
        {
            "python": platform.python_version(),
            "pymunk": pymunk.version,
            "numpy": numpy.__version__,
            "scipy": scipy.__version__,
        }
    )
