"""The fill: particles drawn, put on a loose lattice (distributed) or poured from a spout over
the centre line (concentric), and settled until the bed's rms speed falls below
``[filling].settle_speed_m_per_s``. One ``numpy.random.Generator`` draws every random number,
in a fixed order, so a fill is deterministic for a scenario and seed (:mod:`dem.simulation`).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from silo_io.scenario import Scenario

from .bodies import Bodies, damp_spin
from .cohesion import Cohesion
from .progress import Progress
from .space import (
    FrontBackFriction,
    add_particle_constraints,
    add_particles,
    add_walls,
    new_space,
)

#: Spacing of the loose lattice the fill starts from, in largest diameters: loose enough
#: that the collapsing column rearranges into a random packing rather than a crystal.
LATTICE_PITCH = 1.35
#: Width of the concentric pour's spout, in largest diameters.
POUR_SPOUT_DIAMETERS = 3


@dataclass(frozen=True)
class SettledBed:
    """What the fill hands the discharge.

    Attributes
    ----------
    positions_m : (N, 2) settled positions [m]
    radii_m : (N,) radii [m]
    settle_time_s : simulated fill and settling time [s]
    settle_rms_m_per_s : rms particle speed when settling stopped [m/s]
    """

    positions_m: np.ndarray
    radii_m: np.ndarray
    settle_time_s: float
    settle_rms_m_per_s: float


def fill_and_settle(
    scenario: Scenario,
    rng: np.random.Generator,
    progress: Progress,
    timing: dict,
    damp: Callable[[Bodies, np.ndarray], None] | None = None,
) -> SettledBed:
    """Fill the silo and let the bed settle.

    Parameters
    ----------
    scenario : the run's scenario
    rng : the run's generator (the fill's draws come first in it)
    progress : the run's progress report
    timing : the run's wall-time counters (``step_s``, ``steps``), added to
    damp : the spin damping a step applies (default :func:`dem.bodies.damp_spin`; the
        simulator passes its own so that a test can interrupt the fill there)

    Returns
    -------
    SettledBed
    """
    s = scenario
    g, m, f = s.geometry, s.material, s.filling
    damp = damp or (lambda handle, rec: damp_spin(s, handle, rec))
    radii = draw_radii(s, rng)
    n = len(radii)
    pitch = m.max_diameter_m * LATTICE_PITCH
    space = new_space(s, n)
    dt = s.numerics.time_step_s
    pos, spawn_z, band = fill_layout(s, rng, n, space)
    angles = rng.uniform(0, 2 * np.pi, n) if m.shape == "polygon" else None
    bodies, joints = [], []  # a pour adds its particles row by row
    if f.method == "distributed":
        bodies = add_particles(space, m, pos, radii, angles)
        joints = add_particle_constraints(space, m, bodies, radii)
    handle = Bodies(space, bodies)
    fb = FrontBackFriction(
        m, joints, np.array([b.mass for b in bodies]), radii[: len(bodies)], g.width_m
    )
    cohesion = Cohesion(m, space)
    t = 0.0
    added = len(bodies)
    per_row = max(1, int(round(band / pitch))) if f.method == "concentric" else 0
    next_spawn = 0.0
    t_min = 0.5 * math.sqrt(2 * max(g.height_m, 0.1) / 9.81)  # at least a fall time
    idx, rec = handle.read() if cohesion.on else (None, None)
    while True:
        if f.method == "concentric" and added < n and t >= next_spawn:
            k = min(per_row, n - added)
            pour_row(m, space, fb, handle, pos, radii, angles, slice(added, added + k), spawn_z)
            added += k
            next_spawn += k / f.pour_rate_particles_per_s
            if cohesion.on:
                idx, rec = handle.read()  # the pour changed the native body order
        cohesion.apply(handle.particles_of, idx, handle.alive)
        t0 = time.perf_counter()
        space.step(dt)
        timing["step_s"] += time.perf_counter() - t0
        timing["steps"] += 1
        t += dt
        idx, rec = handle.read()
        damp(handle, rec)
        if timing["steps"] % 100 == 0:
            live = idx >= 0
            fb.update(idx[live], rec[live, 0], rec[live, 1])
            rms = math.sqrt(float(np.mean(rec[live, 2] ** 2 + rec[live, 3] ** 2)))
            progress.fill(t, added, n, rms)
            if added == n and t > t_min and rms < f.settle_speed_m_per_s:
                break
            if t > f.settle_time_limit_s + (
                n / f.pour_rate_particles_per_s if f.method == "concentric" else 0.0
            ):
                break
    if rms >= f.settle_speed_m_per_s:
        _warn_unsettled(s, rms)
    return SettledBed(_positions(handle, n), radii, t, rms)


def _positions(handle: Bodies, n: int) -> np.ndarray:
    """(n, 2) every particle's position [m], in particle order."""
    idx, rec = handle.read()
    out = np.empty((n, 2))
    live = idx >= 0
    out[idx[live]] = rec[live, :2]
    return out


def _warn_unsettled(s: Scenario, rms: float) -> None:
    """The run goes on (summary "settled": false), but never silently."""
    f = s.filling
    print(
        f"{s.name}: warning: settling stopped at its time limit ([filling]."
        f"settle_time_limit_s = {f.settle_time_limit_s:g} s) with the bed still moving "
        f"(rms speed {rms:.3g} m/s > settle_speed_m_per_s = "
        f"{f.settle_speed_m_per_s:g}); raise the limit or the speed",
        file=sys.stderr,
    )


def draw_radii(scenario: Scenario, rng: np.random.Generator) -> np.ndarray:
    """The particles' radii, uniform within the polydispersity.

    Parameters
    ----------
    scenario : the run's scenario (its fill's particle count, the material's size)
    rng : the run's generator

    Returns
    -------
    numpy.ndarray
        (N,) radii [m]
    """
    s = scenario
    n = s.filling.count_for(s.geometry, s.material)
    m = s.material
    return m.diameter_m / 2 * (1 + m.polydispersity * (2 * rng.random(n) - 1))


def lattice(
    scenario: Scenario, n: int, rng: np.random.Generator, x_lo: float, x_hi: float, z0: float
) -> np.ndarray:
    """Jittered lattice sites for ``n`` particles between ``x_lo`` and ``x_hi``, rows up from
    ``z0``, skipping sites behind hopper walls.

    Parameters
    ----------
    scenario : the run's scenario
    n : the sites wanted
    rng : the run's generator
    x_lo, x_hi : the band's edges [m]
    z0 : the height the rows start above [m]

    Returns
    -------
    numpy.ndarray
        (n, 2) sites [m]
    """
    s = scenario
    pitch = s.material.max_diameter_m * LATTICE_PITCH
    ncol = max(1, int((x_hi - x_lo) / pitch - 0.5))
    gap = (x_hi - x_lo - (ncol + 0.5) * pitch) / 2
    sites = []
    row = 0
    hop = s.geometry.hopper_segments()
    while len(sites) < n:
        z = z0 + (row + 0.5) * pitch
        shift = rng.uniform(0, pitch / 2)  # rows do not stack in columns
        for c in range(ncol):
            x = x_lo + gap + (c + 0.5) * pitch + shift
            if all(_inside_hopper(seg, x, z, pitch / 2) for seg in hop):
                sites.append((x, z))
        row += 1
    sites = np.array(sites[:n])
    jitter = (pitch - s.material.max_diameter_m) / 2
    return sites + rng.uniform(-jitter, jitter, size=sites.shape)


def fill_layout(scenario: Scenario, rng, n: int, space) -> tuple[np.ndarray, float, float]:
    """The particles' starting lattice and the walls for the fill.

    Parameters
    ----------
    scenario : the run's scenario
    rng : the run's generator
    n : the particles
    space : the fill's space (the walls are added to it)

    Returns
    -------
    positions : (n, 2) starting positions [m]
    spawn_z : the pour's spawn height [m] (0 for a distributed fill)
    band : the spout's width [m] (0 for a distributed fill)
    """
    g, m, f = scenario.geometry, scenario.material, scenario.filling
    pitch = m.max_diameter_m * LATTICE_PITCH
    if f.method == "distributed":
        # Uniform rain over the whole width: a loose column collapses onto the floor.
        pos = lattice(scenario, n, rng, 0.0, g.width_m, 0.0)
        top = max(g.height_m, float(pos[:, 1].max()) + pitch)
        add_walls(space, g, m, top, with_gate=True)
        return pos, 0.0, 0.0
    # Concentric pour: a stream from a narrow spout over the silo's centre line.
    band = min(g.width_m, POUR_SPOUT_DIAMETERS * m.max_diameter_m)  # a narrow spout
    x_c = min(max(g.width_m / 2, band / 2), g.width_m - band / 2)
    spawn_z = g.height_m + 2 * pitch
    pos = lattice(scenario, n, rng, x_c - band / 2, x_c + band / 2, spawn_z)
    add_walls(space, g, m, spawn_z + 4 * pitch, with_gate=True)
    return pos, spawn_z, band


def pour_row(m, space, fb, handle, pos, radii, angles, sl: slice, spawn_z: float) -> None:
    """One row of the concentric pour: the particles ``sl`` of the lattice put in at the
    spout's height, falling at 1 m/s.

    Parameters
    ----------
    m : the material
    space : the fill's space
    fb : its front/back-wall friction, extended by the row's joints
    handle : its bodies, extended by the row's
    pos, radii, angles : the whole lattice's positions [m], radii [m], angles [rad] (or None)
    sl : the row's particles
    spawn_z : the spout's height [m]
    """
    rows = pos[sl].copy()
    rows[:, 1] = spawn_z + (rows[:, 1] - rows[:, 1].min())
    new = add_particles(space, m, rows, radii[sl], None if angles is None else angles[sl])
    new_joints = add_particle_constraints(space, m, new, radii[sl])
    fb.extend(new_joints, np.array([b.mass for b in new]), radii[sl])
    for b in new:
        b.velocity = (0.0, -1.0)
    handle.extend(new)


def _inside_hopper(seg, x: float, z: float, margin: float) -> bool:
    """True when (x, z) lies on the solid's side of a hopper wall, by at least ``margin``."""
    (x0, z0), (x1, z1) = seg
    if z >= z1:
        return True
    # the wall's x at height z; the solid is on the side of the outlet's far edge
    xw = x0 + (x1 - x0) * (z - z0) / (z1 - z0)
    cos = abs(z1 - z0) / math.hypot(x1 - x0, z1 - z0)
    return x > xw + margin / cos if x1 < x0 else x < xw - margin / cos
