"""Design-time comparison of adaptive-seeding pilots (issue 14 item 5; ``docs/uncertainty.md``).

Reads finished runs (the first is the pilot), builds each design's template from the pilot's
synthetic experiment, reads the other runs at it and prints the jump rule's and the inverted
V's RMS FCB error [d] against the standard template on the same runs. The designs: the
shipped one (the inverted V and its bootstrap interval, :func:`silo.validation.adaptive_points`)
and four made from the stream-tube fan's edge and its linearised interval. Run on the design
scenarios only (tiny, model-silo-shallow), so the held-out scenarios the scorecard reports did
not shape the choice.

    python benchmarks/pilot_designs.py out/adapt/tiny/runs/tiny-*-seed{1,2,3,4,5,6}
    python benchmarks/pilot_designs.py --fan-bootstrap 100 out/adapt/tiny/runs/...
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from analysis.core.geometry import geometry_of
from analysis.core.tracer_groups import on_heights
from analysis.inverse.residence_field import ResidenceField
from analysis.inverse.stream_tubes import StreamTubeError, fit_stream_tubes
from analysis.methods.intervals import bootstrap_interval
from analysis.models.kinematic_fit import discharge_of
from analysis.validation.scorecard import score_fcb_methods
from analysis.validation.synthetic import MeasurementModel
from silo.validation import adaptive_points, build_table
from silo_io.run_log import read_run

METHODS = ("jump rule", "inverted V")
TRUTHS = ("displacement", "absolute_speed")


def fan_pilot(table, n_boot: int = 0):
    """The fan's edge and its 90 % interval on the pilot's experiment alone (its mean rate: a
    real pilot has no truth window): linearised at the fit, or with ``n_boot`` resamples the
    bootstrap over markers (``silo validate --fan-bootstrap``)."""
    e = table.experiment
    rate = float(e.discharge_rate_m3_s)

    def fan_of(t):
        field = ResidenceField.from_table(t, e.discharge_time_s, mode="jump")
        field = field.steady_equivalent(discharge_of(e), rate)
        return fit_stream_tubes(geometry_of(t), field, rate, n_tubes=4)

    fan = fan_of(table)
    if n_boot:
        iv = bootstrap_interval(fan_of, table, n_boot=n_boot, errors=(ValueError, StreamTubeError))
    else:
        iv = fan.edge_interval()
    return fan.z_m, {b: np.abs(v) for b, v in fan.fcb_m.items()}, iv.lo_m, iv.hi_m


def _side(e_, l_, h_, s, k, std, mode):
    """One side's marker distances [m] for a design ``mode``."""
    if mode == "interval":  # the interval widened by a third spacing, as the shipped rule
        return np.linspace(l_ - s / 3, h_ + s / 3, k)
    if mode == "wide":  # the interval, at least +- one standard spacing
        return np.linspace(min(l_, e_ - s), max(h_, e_ + s), k)
    if mode == "hybrid":  # the first and last standard markers kept, the rest over the interval
        inner = np.linspace(min(l_, e_ - s), max(h_, e_ + s), k - 2)
        return np.concatenate([[std[std > 0][0]], inner, [std[std > 0][-1]]])
    return e_ + s * (np.arange(k) - (k - 1) / 2)  # "shift": standard spacing on the edge


def fan_points(table, pilot, mode):
    """A template from the fan pilot: per level the centre and, per side, the standard count."""
    z_p, est, lo, hi = pilot
    g = table.geometry
    walls = {"left": g["outlet_centre_m"], "right": g["width_m"] - g["outlet_centre_m"]}
    zs, offs = [], []
    for lv in np.unique(table.level):
        m = table.level == lv
        z = float(table.z_m[m][0])
        std = np.sort(np.unique(table.offset_m[m]))
        n, s = len(std), float(np.median(np.diff(std)))
        pts = [0.0]
        for side, wall in walls.items():
            b = side if side in est else "right"
            e_, l_, h_ = (float(on_heights(v[b], z_p, np.array([z]))[0]) for v in (est, lo, hi))
            e_ = e_ if np.isfinite(e_) else wall / 2
            l_, h_ = (l_, h_) if np.isfinite(l_) and np.isfinite(h_) else (e_, e_)
            c = np.clip(_side(e_, l_, h_, s, (n - 1) // 2, std, mode), s / 6, wall - s / 6)
            pts += list((-1.0 if side == "left" else 1.0) * c)
        pts = sorted(set(np.round(pts, 6)))[:n]
        zs += [z] * len(pts)
        offs += pts
    return np.array(zs), np.array(offs)


def main(dirs: list[str], n_boot: int = 0) -> None:
    mm = MeasurementModel()
    seeds = [int(d.rsplit("seed", 1)[1]) for d in dirs]
    logs = [read_run(Path(d) / "run.mcap", particles="first", fields=True) for d in dirs]
    std = [build_table(d, mm, s, None, lg) for d, s, lg in zip(dirs, seeds, logs)]
    pilot = fan_pilot(std[0], n_boot)
    designs = {"standard": None, "inverted V (shipped)": adaptive_points(std[0], std[0].geometry)}
    for mode in ("interval", "wide", "hybrid", "shift"):
        designs[f"fan, {mode}"] = fan_points(std[0], pilot, mode)
    rms = {}
    for name, pts in designs.items():
        runs = []
        for d, s, lg, st in zip(dirs[1:], seeds[1:], logs[1:], std[1:]):
            sc = score_fcb_methods(st if pts is None else build_table(d, mm, s, pts, lg), lg)
            runs.append([sc.methods[m][t].rms_d for m in METHODS for t in TRUTHS])
        rms[name] = np.nanmean(np.array(runs, float), axis=0)
    cols = [f"{m} / {t}" for m in METHODS for t in TRUTHS]
    print("| design | " + " | ".join(cols) + " |")
    print("|---|" + "---|" * len(cols))
    for name, r in rms.items():
        gain = 100 * (1 - r / rms["standard"])
        print(
            f"| {name} | " + " | ".join(f"{a:.1f} d ({g:+.0f} %)" for a, g in zip(r, gain)) + " |"
        )


if __name__ == "__main__":
    args = sys.argv[1:]
    boot = 0
    if args[:1] == ["--fan-bootstrap"]:  # the fan pilot's interval by that many refits
        boot, args = int(args[1]), args[2:]
    main(args, boot)
