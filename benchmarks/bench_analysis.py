"""Benchmark of the analysis models (issue 4 item 7, issue 5 item 6): wall time of

- predicting every tracer of the model silo (Table 3.3: 8 levels x 26 tracers x 3 tests, the
  thesis's B = 6.6 mm, h_t = 100 mm) by the engineering model;
- fitting B and h_t to BDC1-3 (three starts) and B alone;
- fitting B and h_t to Test PCB with the varying rate Eq. (6.4).

Each timing is the best of ``--repeat`` runs (the machine's noise is one-sided).

    python benchmarks/bench_analysis.py --out docs/performance_analysis.md
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from analysis.core.geometry import geometry_from_header
from analysis.models.engineering_model import predict
from analysis.models.kinematic_fit import fit_engineering_model, model_inputs
from analysis.thesis.loaders import load_table_3_3
from analysis.thesis.tables import load_table_4_2, pcb_discharge_rate_m3_s

COLD: list[float] = []


def best(fn, repeat: int) -> tuple[float, object]:
    """Best of ``repeat`` wall times; the first (cold: caches empty) is kept in COLD."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    COLD.append(times[0])
    return min(times), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="markdown file to write (default: print)")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    rows = _model_rows(a.repeat) + _inverse_rows(a.repeat)
    lines = [
        f"Machine: {platform.processor() or platform.machine()}, Python "
        f"{platform.python_version()}; best of {a.repeat}.",
        "",
        "| task | wall time [s] | first (cold) run [s] | target |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {name} | {t:.2f} | {c:.2f} | {target} |" for (name, t, target), c in zip(rows, COLD)
    ]
    text = "\n".join(lines) + "\n"
    if a.out:
        Path(a.out).write_text(text)
    print(text)
    return 0


def _model_rows(repeat: int) -> list:
    """(task, best wall time [s], target) of the engineering model's tasks on Tables 3.3, 4.2."""
    bdc = load_table_3_3()
    g = geometry_from_header(bdc.geometry)
    inputs = model_inputs(bdc)
    rows = []
    t, p = best(
        lambda: predict(g, bdc.offset_m, bdc.z_m, B_m=0.0066, top_layer_m=0.1, **vars(inputs)),
        repeat,
    )
    rows.append(
        (
            "predict every tracer of the model silo (Table 3.3, "
            f"{len(bdc)} tracers, {len(np.unique(np.c_[bdc.offset_m, bdc.z_m], axis=0))} positions)",
            t,
            "< 1 s",
        )
    )
    t, (par, res) = best(lambda: fit_engineering_model(bdc, g), repeat)
    rows.append(
        (
            f"fit B and h_t to BDC1-3 (scan 13 B x 5 h_t, least squares from the 2 best; {res.nfev} evaluations in the last)",
            t,
            "< 10 s",
        )
    )
    t, _ = best(
        lambda: fit_engineering_model(bdc, g, fit_top_layer=False, top_layer0_m=0.1), repeat
    )
    rows.append(
        (
            "fit B alone to BDC1-3 (h_t = 100 mm; scan of 41 B, bounded search at 3 minima)",
            t,
            "< 10 s",
        )
    )
    full = load_table_4_2()
    pcb = full.select(np.isfinite(full.residence_s))
    t, _ = best(lambda: fit_engineering_model(pcb, rate=pcb_discharge_rate_m3_s), repeat)
    rows.append(("fit B and h_t to Test PCB, varying rate Eq. (6.4)", t, "-"))
    return rows


def _inverse_rows(repeat: int) -> list:
    """(task, best wall time [s], target) of the inverse analysis on Table 8.1 (issue 5 item 6)."""
    from analysis.core.geometry import HalfCylinderGeometry
    from analysis.inverse.residence_field import ResidenceField
    from analysis.inverse.single_path import fcb_at_time, fit_path
    from analysis.thesis.tables import load_inverse_table, load_table_8_1

    rows = []
    t81 = load_table_8_1()
    field = ResidenceField.from_grid(t81["z_m"], t81["r_m"], t81["residence_s"], 246.0)
    half = HalfCylinderGeometry(0.325, 0.065)
    zn = np.arange(7, 0, -1) / 10
    t, _ = best(lambda: fit_path(half, field, 0.100, zn), repeat)
    rows.append(("one path fit (start 100 mm at level 7, Table 8.1)", t, "< 0.2 s"))
    trials = load_inverse_table("8.2")["r0_m"]
    t, _ = best(
        lambda: fcb_at_time(
            half,
            field,
            zn,
            trials,
            q_exit_m3=4.97e-3,
            q_cone_m3=2.65e-3,
            dilation=0.177,
            fill_height_m=0.87,
            repose_deg=34.0,
        ),
        repeat,
    )
    rows.append(("time-dependent FCB at 10 s: 6 trials and the constrained solve", t, "< 2 s"))
    return rows


if __name__ == "__main__":
    raise SystemExit(main())
