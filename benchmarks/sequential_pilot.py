"""A second, sequential pilot for adaptive seeding (issue 14 item 5, its optional part;
``docs/uncertainty.md``).

The shipped design reads runs 2.. at one template, made from run 1's standard experiment
(:func:`silo.validation.adaptive_points`: the inverted V and its 90 % bootstrap interval). A
sequential design learns from run 2 too: a second pilot, the inverted V and its interval on
what is known after two runs, places the markers of run 3. Two second pilots are measured:

- **pooled**: run 1's standard experiment and run 2's adaptive one together (every marker
  seen so far; the inverted V's rings then hold both templates' offsets);
- **run 2 alone**: run 2's adaptive experiment, whose markers sit in the first pilot's
  interval.

Each ordered triple of distinct finished runs (pilot, second run, scored run) is one
experiment, so three runs give six (not independent: each run is scored twice, under two
pilots). Printed per method and truth: the RMS FCB error [d] of the scored run, mean +- sd over
the triples, on the standard template, the one-pilot template and the two sequential ones;
the gain against the standard template (from the means) and the share of level-sides
answered.

    python benchmarks/sequential_pilot.py out/validation/tiny/runs/tiny-*
"""

from __future__ import annotations

import itertools
import sys
from functools import cache
from pathlib import Path

import numpy as np

from analysis.validation.scorecard import score_fcb_methods
from analysis.validation.synthetic import MeasurementModel
from silo.validation import adaptive_points, build_table
from silo_io.residence_table import ResidenceTable
from silo_io.run_log import read_run

METHODS = ("jump rule", "inverted V")
TRUTHS = ("displacement", "relative_speed", "absolute_speed")
DESIGNS = ("standard", "one pilot (shipped)", "sequential, pooled", "sequential, run 2 alone")


def main(dirs: list[str]) -> None:
    mm = MeasurementModel()
    seeds = [int(d.rsplit("seed", 1)[1]) for d in dirs]
    logs = [read_run(Path(d) / "run.mcap", particles="first", fields=True) for d in dirs]
    std = [build_table(d, mm, s, None, lg) for d, s, lg in zip(dirs, seeds, logs)]

    def table_at(i: int, pts) -> ResidenceTable:
        return std[i] if pts is None else build_table(dirs[i], mm, seeds[i], pts, logs[i])

    @cache
    def first_pilot(a: int):
        return adaptive_points(std[a], std[a].geometry)

    @cache
    def second_pilots(a: int, b: int):
        seen = table_at(b, first_pilot(a))
        # the longer discharge's header first: the inverted V needs every pooled time inside it
        both = sorted([std[a], seen], key=lambda t: -t.experiment.discharge_time_s)
        pooled = ResidenceTable.concat(both)
        geom = std[a].geometry
        return (
            adaptive_points(pooled, geom, template=std[a]),
            adaptive_points(seen, geom, template=std[a]),
        )

    def scores(c: int, pts):
        sc = score_fcb_methods(table_at(c, pts), logs[c])
        return [
            (sc.methods[m][t].rms_d, sc.methods[m][t].answered) for m in METHODS for t in TRUTHS
        ]

    rows = {name: [] for name in DESIGNS}
    for a, b, c in itertools.permutations(range(len(dirs)), 3):
        for name, pts in zip(DESIGNS, (None, first_pilot(a), *second_pilots(a, b))):
            rows[name].append(scores(c, pts))
        print(f"pilot {seeds[a]}, second {seeds[b]}, scored {seeds[c]}", file=sys.stderr)
    _print(rows, len(rows["standard"]))


def _print(rows: dict, n: int) -> None:
    cols = [f"{m} / {t}" for m in METHODS for t in TRUTHS]
    print(
        f"{n} ordered triples (pilot, second run, scored run); RMS [d] mean +- sd, gain, answered"
    )
    print("| design | " + " | ".join(cols) + " |")
    print("|---|" + "---|" * len(cols))
    ref = np.array(rows["standard"], float)[:, :, 0]
    for name, r in rows.items():
        r = np.array(r, float)
        rms, ans = r[:, :, 0], r[:, :, 1]
        gain = 100 * (1 - np.nanmean(rms, axis=0) / np.nanmean(ref, axis=0))
        cells = [
            f"{np.nanmean(x):.1f} +- {np.nanstd(x):.1f} ({g:+.0f} %, {np.mean(an):.2f})"
            for x, g, an in zip(rms.T, gain, ans.T)
        ]
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
