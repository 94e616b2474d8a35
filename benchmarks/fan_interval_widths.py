"""Where the stream-tube fan's linearised interval comes from, level by level (issue 14 item
4; the measurement behind ``docs/uncertainty.md``'s session-20 paragraph on the mass-flow
hopper).

For each finished run: the fan of its synthetic experiment as the scorecard fits it
(:func:`analysis.validation.scorecard.fan_fit`), with perfect records and, with
``--timing-sd S``, with that timing error and ``--lost`` of the markers lost (the seed is the
run's, as the validation draws them). Prints per level and side the fan's edge [m], its
linearised 90 % interval's width [mm]
(:meth:`~analysis.inverse.stream_tubes.StreamTubeFit.edge_interval`), the displacement truth
[m], the norm of the Jacobian's column of the level's left edge (how steeply the residuals
change when the edge moves: the width scales with its inverse), and the fit's ``2 cost``
(the residual scatter's numerator). Last, per records, how many level-sides have a width
under 1 mm and the mean width over those with a truth (the scorecard's mean) [mm].

    python benchmarks/fan_interval_widths.py out/validation/mass-flow-hopper/runs/* \\
        --timing-sd 0.045 --lost 0.1
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from analysis.inverse.stream_tubes import one_sided_jacobian
from analysis.validation.scorecard import fan_fit
from analysis.validation.synthetic import MeasurementModel
from analysis.validation.truth_extract import fcb_truth_at_levels
from silo.validation import build_table
from silo_io.run_log import read_run


def widths(run_dir: Path, measurement: MeasurementModel) -> list[tuple]:
    """Rows (level, side, edge [m], width [m], truth [m], |J column|, 2 cost) of one run."""
    log = read_run(run_dir / "run.mcap", particles="first", fields=True)
    fan = fan_fit(build_table(str(run_dir), measurement, log.seed), log)
    interval = fan.edge_interval()
    truth = fcb_truth_at_levels(log, fan.z_m)["displacement"]
    x = np.asarray(fan.result.x, float)
    per = len(x) // len(fan.z_m)
    jac = one_sided_jacobian(fan.residuals, x, batched=True)
    rows = []
    for side, edge in fan.fcb_m.items():
        w = interval.hi_m[side] - interval.lo_m[side]
        for k in range(len(fan.z_m)):
            col = float(np.linalg.norm(jac[:, k * per]))
            t = abs(float(truth[side][k]))
            rows.append((k, side, abs(float(edge[k])), float(w[k]), t, col, 2 * fan.result.cost))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="finished run directories")
    ap.add_argument("--timing-sd", type=float, default=0.0, help="timing error [s]")
    ap.add_argument("--lost", type=float, default=0.1, help="share of markers lost")
    a = ap.parse_args(argv)
    models = [("perfect", MeasurementModel())]
    if a.timing_sd > 0:
        models.append(
            (f"{a.timing_sd:g} s, {a.lost:.0%} lost", MeasurementModel(a.timing_sd, a.lost))
        )
    runs = sorted(a.runs)
    for label, model in models:
        all_w, scored = [], []
        print(f"## {label}")
        print("run | level | side | edge [m] | width [mm] | truth [m] | |J col| | 2 cost")
        for d in runs:
            for k, side, edge, w, t, col, c2 in widths(d, model):
                all_w.append(w)
                if np.isfinite(t):
                    scored.append(w)
                print(
                    f"{d.name} | {k} | {side} | {edge:.3f} | {w * 1e3:.1f} | {t:.3f} | {col:.3g} | {c2:.4g}"
                )
        n_small = int(np.sum(np.asarray(all_w) < 1e-3))
        print(
            f"{n_small} of {len(all_w)} level-sides narrower than 1 mm; mean width where a "
            f"truth exists {np.mean(scored) * 1e3:.1f} mm over {len(scored)}\n"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
