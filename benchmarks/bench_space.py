"""Micro-benchmark of pymunk choices on one settled 5,000-disk bed (10 mm, mu 0.3, mu_r 2.5): Space.step time with the
default bounding-box tree vs the spatial hash, BASELINE vs AUTO (AVX2) solver, with and
without the rolling-resistance motors, and a space rebuilt from the settled positions vs the
one that ran the fill. Also the cost of reading all positions in a Python loop vs pymunk.batch.

    python benchmarks/bench_space.py
"""

from __future__ import annotations

import sys
import time

import numpy as np
import pymunk
import pymunk.batch as pb

from dem.space import add_particle_constraints, add_particles, add_walls

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from bench_dem import sized_scenario  # noqa: E402


def build(
    scen, pos, radii, *, spatial_hash=True, auto=True, motors=True, iterations=None, threaded=False
) -> pymunk.Space:
    """A space of the settled bed; ``motors``: the material's per-particle constraints
    (rolling-resistance motors, front/back-wall friction); ``threaded``: pymunk's threaded
    space with two threads."""
    s = pymunk.Space(threaded=threaded)
    if threaded:
        s.threads = 2
    s.gravity = (0.0, -9.81)
    s.iterations = iterations or scen.numerics.solver_iterations
    s.collision_slop = scen.slop_m
    if spatial_hash:
        s.use_spatial_hash(scen.material.max_diameter_m, 2 * len(radii))
    if not threaded:  # the threaded space has its own solver; its mode cannot be set
        s.solver_mode = pymunk.SolverMode.AUTO if auto else pymunk.SolverMode.BASELINE
    add_walls(s, scen.geometry, scen.material, scen.geometry.height_m, with_gate=True)
    bodies = add_particles(s, scen.material, pos, radii)
    if motors:
        add_particle_constraints(s, scen.material, bodies, radii)
    return s


def ms_per_step(space: pymunk.Space, n: int = 300) -> float:
    for _ in range(20):
        space.step(1e-3)
    t = time.perf_counter()
    for _ in range(n):
        space.step(1e-3)
    return 1e3 * (time.perf_counter() - t) / n


def main() -> int:
    scen = sized_scenario(5000, 1.0)
    rng = np.random.default_rng(1)
    # settle once, with the production settings
    from dem.simulation import Simulation

    sim = Simulation(scen, progress=False)
    from dem.progress import Progress

    with Progress(False, "") as pr:
        pos, radii = sim._fill(rng, pr)
    print(f"settled {len(radii)} disks", flush=True)
    rows = []
    for label, kw in (
        ("spatial hash, AUTO, motors (production)", {}),
        ("bounding-box tree, AUTO, motors", {"spatial_hash": False}),
        ("spatial hash, BASELINE, motors", {"auto": False}),
        ("spatial hash, AUTO, no motors", {"motors": False}),
        ("spatial hash, AUTO, motors, 6 iterations", {"iterations": 6}),
        ("spatial hash, AUTO, motors, 20 iterations", {"iterations": 20}),
    ):
        rows.append((label, ms_per_step(build(scen, pos, radii, **kw))))
        print(f"{label:45s} {rows[-1][1]:6.2f} ms/step", flush=True)
    space = build(scen, pos, radii)
    bodies = [b for b in space.bodies]
    t = time.perf_counter()
    for _ in range(50):
        _ = [(b.position.x, b.position.y) for b in bodies]
    loop = 1e3 * (time.perf_counter() - t) / 50
    buf = pb.Buffer()
    t = time.perf_counter()
    for _ in range(50):
        buf.clear()
        pb.get_space_bodies(space, pb.BodyFields.POSITION, buf)
        np.frombuffer(buf.float_buf())
    batch = 1e3 * (time.perf_counter() - t) / 50
    print(f"read {len(bodies)} positions: Python loop {loop:.2f} ms, pymunk.batch {batch:.3f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
