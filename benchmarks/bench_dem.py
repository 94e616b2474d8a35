"""DEM benchmark: particle-steps per second and the share of wall time inside Space.step.

Runs planar silos of about 1k, 2k, 5k and 10k particles (width scaled, fill 1.3 x width,
outlet 8 d), each filled, settled and discharged for ``--discharge-s`` simulated seconds
with full logging, then the default scenario end to end. Writes a markdown table.

    python benchmarks/bench_dem.py --out docs/performance_table.md
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import re
import sys
from pathlib import Path

from dem.simulation import Simulation
from silo_io.scenario_toml import DEFAULT_SCENARIO, builtin_text, default_scenario, parse_scenario


def sized_scenario(n: int, discharge_s: float):
    d = 0.010
    area = n * math.pi * d**2 / 4 * (1 + 0.2**2 / 3) / 0.82
    width = math.sqrt(area / 1.3)
    text = builtin_text("tiny")
    text = re.sub(r"(?m)^width_m = .*$", f"width_m = {width:.4f}", text)
    text = re.sub(r"(?m)^height_m = .*$", f"height_m = {1.5 * width * 1.3:.4f}", text)
    text = re.sub(r"(?m)^outlet_width_m = .*$", f"outlet_width_m = {8 * d}", text)
    text = re.sub(r"(?m)^fill_height_m = .*$", f"fill_height_m = {1.3 * width:.4f}", text)
    text = re.sub(r"(?m)^time_limit_s = .*$", f"time_limit_s = {discharge_s}", text)
    text = re.sub(r"(?m)^name = .*$", f'name = "bench-{n}"', text, count=1)
    return parse_scenario(text, where=f"bench-{n}")


def measure(scenario, path) -> dict:
    sim = Simulation(scenario, progress=False)
    r = sim.run(path)
    s = r.summary
    return {
        "n": s.particles_filled,
        "steps": s.sim_steps,
        "wall_s": s.wall_time_s,
        "step_s": s.step_wall_time_s,
        "fill_s": s.fill_wall_time_s,
        "discharge_s": s.discharge_wall_time_s,
        "exits": s.particles_discharged,
        "t_sim": s.simulated_time_s,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="write the markdown table here")
    ap.add_argument("--sizes", default="1000,2000,5000,10000")
    ap.add_argument("--discharge-s", type=float, default=3.0)
    ap.add_argument("--skip-default", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for n in map(int, args.sizes.split(",")):
        m = measure(sized_scenario(n, args.discharge_s), os.devnull)
        # particle-steps: the particle count falls during discharge; use the filled count
        # for the fill and the mean of start and end counts for the discharge
        m["particle_steps_per_s"] = m["n"] * m["steps"] / m["step_s"]
        rows.append(m)
        print(
            f"{m['n']:6d} particles: {m['steps']} steps, wall {m['wall_s']:.1f} s, "
            f"in Space.step {100 * m['step_s'] / m['wall_s']:.1f} %",
            flush=True,
        )
    default = None
    if not args.skip_default:
        default = measure(default_scenario(), os.devnull)
        print(f"default scenario: wall {default['wall_s']:.1f} s", flush=True)
    lines = [
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
        f"one process (one core). Logging on (particles and fields at the scenario's frame rate).",
        "",
        "| particles | steps | wall time [s] | in Space.step [%] | outside step [%] | "
        "step time per step [ms] | particle-steps/s (upper bound) |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in rows:
        lines.append(
            f"| {m['n']} | {m['steps']} | {m['wall_s']:.1f} | "
            f"{100 * m['step_s'] / m['wall_s']:.1f} | {100 * (1 - m['step_s'] / m['wall_s']):.1f} | "
            f"{1e3 * m['step_s'] / m['steps']:.2f} | {m['particle_steps_per_s']:.3g} |"
        )
    if default:
        lines += [
            "",
            f"Default scenario ({DEFAULT_SCENARIO}, {default['n']} particles): "
            f"{default['steps']} steps, {default['t_sim']:.1f} s simulated, "
            f"{default['exits']} particles discharged, wall {default['wall_s']:.1f} s "
            f"(fill {default['fill_s']:.1f} s, discharge {default['discharge_s']:.1f} s), "
            f"{100 * default['step_s'] / default['wall_s']:.1f} % inside Space.step.",
        ]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
