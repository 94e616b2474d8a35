"""Per-step cost of the calibrated material against the disk bed, and pymunk's threaded solver
(issue 11 item 7).

One settled bed of each scenario (its own fill, production settings); then ``Space.step``
timed on a space rebuilt from it, as the discharge does: disks with rolling-resistance motors
(the near-mass-flow bed), polygons without motors, polygons with the front/back-wall
friction constraints, and the same in pymunk's threaded space (``Space(threaded=True)``,
``threads = 2``; Chipmunk's "hasty" space, which solves in parallel and whose results may
depend on the thread timing, so runs that must be deterministic keep it off).

    python benchmarks/bench_material.py disk-bed-concentric model-silo-concentric \
        --out docs/performance_material.md
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_space import build, ms_per_step  # noqa: E402


def settled(scen):
    from dem.progress import Progress
    from dem.simulation import Simulation

    sim = Simulation(scen, progress=False)
    with Progress(False, "") as pr:
        return sim._fill(np.random.default_rng(scen.numerics.seed), pr)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--out", default=None, help="markdown table to write")
    args = ap.parse_args(argv)
    from silo_io.scenario_toml import load_scenario

    rows = []
    for name in args.scenarios:
        scen = load_scenario(name)
        pos, radii = settled(scen)
        m = scen.material
        label = f"{name}: {len(radii)} {m.shape}s" + (
            f" ({m.polygon_sides} sides)" if m.shape == "polygon" else ""
        )
        configs = [("production", {})]
        if m.rolling_resistance > 0 or m.front_back_friction > 0:
            configs.append(("no per-particle constraints", {"motors": False}))
        configs.append(("threaded, 2 threads", {"threaded": True}))
        for what, kw in configs:
            ms = ms_per_step(build(scen, pos, radii, **kw))
            rows.append((label, what, len(radii), ms))
            print(
                f"{label:50s} {what:30s} {ms:7.2f} ms/step "
                f"({len(radii) / ms * 1e3:.2e} particle-steps/s)",
                flush=True,
            )
    if args.out:
        lines = [
            "| scenario | configuration | particles | ms per step | particle-steps/s |",
            "|---|---|---|---|---|",
        ]
        lines += [f"| {a} | {b} | {n:,} | {ms:.2f} | {n / ms * 1e3:.2e} |" for a, b, n, ms in rows]
        Path(args.out).write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
