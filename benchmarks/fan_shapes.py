"""The shaped stream-tube fan beside the scorecard's (issue 14 items 1 and 4; the measurement
behind ``docs/uncertainty.md``'s session-21 paragraph on shaped fans).

For each finished run: its synthetic experiment (measurement model off) scored by the fan
exactly as the scorecard scores it (:func:`analysis.validation.scorecard.score_inverse`), once
free at every level (the scorecard's fan) and once per ``--degrees`` D shaped (each
streamline's parameters a polynomial of degree D in height,
:func:`~analysis.inverse.stream_tubes.fit_stream_tubes`'s ``degree``). Prints per scenario
(the runs' directory names without their hash and seed) and fan, the mean over its runs of:
the edge's RMS error against the displacement, relative-speed and absolute-speed truths [d],
the share of the truth inside the linearised 90 % interval pooled over the runs' level-sides
(displacement truth), that interval's mean width [d], the relative RMS error of the tube
speeds, and the fitting time [s].

    python benchmarks/fan_shapes.py out/validation/*/runs/* --degrees 1,2
"""

from __future__ import annotations

import argparse
import re
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from analysis.validation.scorecard import score_inverse
from analysis.validation.synthetic import MeasurementModel
from silo.validation import build_table
from silo_io.run_log import read_run

TRUTHS = ("displacement", "relative_speed", "absolute_speed")


def shapes(run_dir: Path, degrees=(1, 2)) -> list[tuple]:
    """Rows (degree or None, the fan's :class:`~analysis.validation.records.InverseScore`,
    its wall time [s]) of one run: the scorecard's fan first, then one per degree."""
    log = read_run(run_dir / "run.mcap", particles="first", fields=True)
    table = build_table(str(run_dir), MeasurementModel(), log.seed)
    rows = []
    for degree in (None, *degrees):
        t0 = time.perf_counter()
        inv = score_inverse(table, log, degree=degree)
        rows.append((degree, inv, time.perf_counter() - t0))
    return rows


def scenario_of(run_dir: Path) -> str:
    """A cached run's scenario: its directory name without the hash and the seed."""
    return re.sub(r"-[0-9a-f]{10}-seed\d+$", "", run_dir.name)


def table_rows(scored: dict) -> list[str]:
    """Markdown rows from scenario -> degree -> list of (InverseScore, wall time)."""
    out = []
    for scenario, by_degree in sorted(scored.items()):
        for degree, runs in by_degree.items():
            ok = [(inv, w) for inv, w in runs if inv.error is None]
            rms = [np.mean([inv.fcb[t].rms_d for inv, _ in ok]) for t in TRUTHS]
            d = [inv.fcb["displacement"] for inv, _ in ok]
            covered, n = sum(e.covered for e in d), sum(e.covered_n for e in d)
            width = np.mean([e.interval_width_d for e in d])
            speed = np.nanmean([inv.speed_rel_rms for inv, _ in ok])
            wall = np.mean([w for _, w in runs])
            fan = "free" if degree is None else f"degree {degree}"
            out.append(
                f"| {scenario} ({len(runs)}) | {fan} | "
                + " / ".join(f"{x:.1f}" for x in rms)
                + f" | {covered / max(n, 1):.2f} ({covered}/{n}) | {width:.1f} | {speed:.2f} "
                f"| {wall:.2f} |"
            )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="finished run directories")
    ap.add_argument("--degrees", default="1,2", help="shaped fans' degrees, comma-separated")
    a = ap.parse_args(argv)
    degrees = tuple(int(k) for k in a.degrees.split(","))
    scored: dict = defaultdict(lambda: defaultdict(list))
    for run in sorted(a.runs):
        for degree, inv, wall in shapes(run, degrees):
            scored[scenario_of(run)][degree].append((inv, wall))
        print(f"scored {run.name}", flush=True)
    print(
        "| scenario (runs) | fan | edge RMS disp / rel / abs [d] | linearised 90 % holds the "
        "displacement truth | width [d] | speed rel. RMS | fit and scoring [s] |"
    )
    print("|---|---|---|---|---|---|---|")
    print("\n".join(table_rows(scored)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
