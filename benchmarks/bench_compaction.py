"""How far the settled bed is compressed by pymunk's iterative contact solver (issue 11).

A column of the shipped hexagons (0.15 m wide, the model silo's 0.87 m fill) is filled and
settled, then discharged for 0.25 s; the packing fraction of its first frame
(``summary.packing_fraction_initial``, the solid area over the cell area of the occupied
truth cells) and the settled fill height are printed per solver-iteration count and particle
size. Rigid polygons cannot fill more than the plane (packing 1), and the shipped hexagons
converge to about 0.915 with the iterations (0.918 at 80, 0.915 at 160). A value above that
means the particles overlap: the impulse solver has
not converged under the weight of the layers above, and the deeper the bed in diameters,
the more it gives.

    python benchmarks/bench_compaction.py --iterations 10 40 --diameters 0.009 0.0045
    python benchmarks/bench_compaction.py --iterations 10 --diameters 0.009 --time-steps 0.001 0.0005
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path


def settle(iterations: int, diameter_m: float, time_step_s: float = 0.001) -> dict:
    from dem.simulation import Simulation
    from silo.calibration import apply_overrides
    from silo_io.scenario_toml import builtin_text, parse_scenario

    s = parse_scenario(
        apply_overrides(
            builtin_text("model-silo-concentric"),
            [
                ("geometry.width_m", 0.15),
                ("numerics.solver_iterations", iterations),
                ("numerics.time_step_s", time_step_s),
                ("material.diameter_m", diameter_m),
                ("discharge.time_limit_s", 0.25),
            ],
        )
    )
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        r = Simulation(s, progress=False).run(Path(tmp) / "run.mcap")
    return {
        "iterations": iterations,
        "time_step_ms": time_step_s * 1000,
        "diameter_mm": diameter_m * 1000,
        "particles": r.summary.particles_filled,
        "layers": round(0.87 / diameter_m),
        "packing_fraction": round(r.summary.packing_fraction_initial, 3),
        "fill_height_m": round(r.summary.fill_height_m, 3),
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, nargs="+", default=[10, 40])
    ap.add_argument("--diameters", type=float, nargs="+", default=[0.009, 0.0045])
    ap.add_argument("--time-steps", type=float, nargs="+", default=[0.001], metavar="DT_S")
    args = ap.parse_args(argv)
    print(
        "| d [mm] | layers | time step [ms] | solver iterations | packing fraction "
        "| fill height [m] (target 0.87) | wall [s] |"
    )
    print("|---|---|---|---|---|---|---|")
    for d in args.diameters:
        for dt in args.time_steps:
            for it in args.iterations:
                r = settle(it, d, dt)
                print(
                    f"| {r['diameter_mm']:g} | {r['layers']} | {r['time_step_ms']:g} | {it} | "
                    f"{r['packing_fraction']} | {r['fill_height_m']} | {r['wall_s']} |",
                    flush=True,
                )
                print(json.dumps(r), file=__import__("sys").stderr)


if __name__ == "__main__":
    main()
