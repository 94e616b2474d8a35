"""Where the stream-tube fan ends from other starts (issue 14 item 1; the measurement behind
``docs/uncertainty.md``'s session-21 paragraph on the fan's start).

For each finished run: its synthetic experiment (measurement model off) fitted by the fan
exactly as the scorecard fits it (:func:`analysis.validation.scorecard.fan_fit`), once from
each starting fan, the semi-infinite kinematic fan of ``factor x B0`` (the centre-line
``B0``; the scorecard's start is factor 1). Prints per start: the cost of the starting fan
itself (a fit of one evaluation, where least squares stops before its first step), the cost
least squares ends at, whether it converged, its evaluations, and the edge's RMS error
against the displacement, relative-speed and absolute-speed truths [d] (the scorecard's
:func:`~analysis.validation.fcb_scores.fcb_errors`). Last, per run, the start a profile scan
of the starting costs would pick, the start that ends lowest, and the centre-line start's
edge error beside the lowest end's.

    python benchmarks/fan_starts.py out/validation/tiny/runs/* --factors 0.2,0.5,1,2,3
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from analysis.models.kinematic_fit import discharge_of
from analysis.validation.fcb_scores import BranchEstimates, fcb_errors, particle_diameter
from analysis.validation.scorecard import fan_fit
from analysis.validation.synthetic import MeasurementModel
from analysis.validation.truth_extract import fcb_truth_at_levels
from silo.validation import build_table
from silo_io.run_log import read_run

FACTORS = (0.2, 0.3, 0.5, 0.7, 1.0, 1.4, 2.0, 3.0)
TRUTHS = ("displacement", "relative_speed", "absolute_speed")


def starts(run_dir: Path, factors=FACTORS, degree: int | None = None) -> list[tuple]:
    """Rows (factor, start cost, end cost, converged, evaluations, edge RMS [d] per truth of
    :data:`TRUTHS`, the fit's wall time [s]) of one run, one per starting factor of ``B0``."""
    log = read_run(run_dir / "run.mcap", particles="first", fields=True)
    table = build_table(str(run_dir), MeasurementModel(), log.seed)
    d, half = particle_diameter(log), log.geometry["width_m"] / 2
    kw = dict(discharge=discharge_of(table.experiment), degree=degree)  # built once a run
    rows = []
    for k in factors:
        start = fan_fit(table, log, starts=(k,), max_nfev=1, **kw).result.cost
        t0 = time.perf_counter()
        fan = fan_fit(table, log, starts=(k,), **kw)
        wall = time.perf_counter() - t0
        truth = fcb_truth_at_levels(log, fan.z_m)
        err = fcb_errors(BranchEstimates(fan.fcb_m), truth, fan.z_m, d, half, score_interval=False)
        rms = tuple(err[t].rms_d for t in TRUTHS)
        rows.append(
            (k, float(start), float(fan.result.cost), fan.converged, fan.result.nfev, *rms, wall)
        )
    return rows


def summary(rows: list[tuple]) -> tuple:
    """(the factor whose starting fan costs least, the factor of the lowest converged end or,
    if none converged, the lowest end, that end's displacement RMS [d], the centre-line
    start's displacement RMS [d])."""
    scan = min(rows, key=lambda r: r[1])[0]
    ended = [r for r in rows if r[3]] or rows
    best = min(ended, key=lambda r: r[2])
    centre = next(r for r in rows if r[0] == 1.0) if any(r[0] == 1.0 for r in rows) else None
    return scan, best[0], best[5], (centre[5] if centre else np.nan)


def distinct_ends(rows: list[tuple], rtol: float = 1e-3) -> int:
    """How many different costs the starts end at (costs within ``rtol`` of the next lower
    one counted as one)."""
    ends = sorted(r[2] for r in rows)
    return 1 + sum(b > a * (1 + rtol) for a, b in zip(ends, ends[1:]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="finished run directories")
    ap.add_argument(
        "--factors",
        default=",".join(f"{k:g}" for k in FACTORS),
        help="starting factors of the centre-line B0, comma-separated",
    )
    ap.add_argument(
        "--degree", type=int, default=None, help="a shaped fan of this degree in height"
    )
    a = ap.parse_args(argv)
    factors = tuple(float(k) for k in a.factors.split(","))
    print(
        "run | factor | start cost | end cost | converged | nfev | RMS disp / rel / abs [d] "
        "| fit [s]"
    )
    tally = dict(runs=0, all_apart=0, centre_lowest=0, scan_finds=0, nearer=0, farther=0)
    wall_centre = wall_all = 0.0
    for run in sorted(a.runs):
        rows = starts(run, factors, a.degree)
        for k, c0, c1, ok, n, *rms, wall in rows:
            print(
                f"{run.name} | {k:g} | {c0:.4g} | {c1:.4g} | {ok} | {n} | "
                + " / ".join(f"{x:.1f}" for x in rms)
                + f" | {wall:.2f}",
                flush=True,
            )
        scan, best, rms_best, rms_centre = summary(rows)
        print(
            f"{run.name}: the lowest starting cost at {scan:g} x B0, the lowest end from "
            f"{best:g} x B0 ({rms_best:.1f} d from the displacement truth; the centre-line "
            f"start's end: {rms_centre:.1f} d)\n",
            flush=True,
        )
        wall_centre += sum(r[-1] for r in rows if r[0] == 1.0)
        wall_all += sum(r[-1] for r in rows)
        tally["runs"] += 1
        tally["all_apart"] += distinct_ends(rows) == len(rows)
        tally["centre_lowest"] += best == 1.0
        tally["scan_finds"] += scan == best
        tally["nearer"] += rms_best < rms_centre - 0.05
        tally["farther"] += rms_best > rms_centre + 0.05
    t = tally
    print(
        f"{t['runs']} runs: every start ends at its own cost in {t['all_apart']}; the "
        f"centre-line start ends lowest in {t['centre_lowest']}; the lowest starting cost "
        f"picks the lowest end in {t['scan_finds']}; the lowest end is nearer the displacement "
        f"truth than the centre-line start's in {t['nearer']}, farther in {t['farther']} "
        f"(by more than 0.05 d); fitting took {wall_all:.1f} s from every start, "
        f"{wall_centre:.1f} s from the centre-line one"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
