"""The 2-D Beverloo law measured on a scenario's material (issue 11 item 5).

Runs the scenario at several outlet widths (6-14 mean diameters by default) and seeds on
Dask (a LocalCluster, or ``--scheduler``), cached by scenario hash in ``OUT/runs`` like
``silo validate`` (a rerun only fits), with a shallow fill and a short time limit: only the
steady rate is wanted. Fits the planar Beverloo law

    W = C sqrt(g) (D - k d)^n        (bulk area rate per unit depth [m^2/s])

by ``scipy.optimize.curve_fit`` (C, k, n free, standard errors from the covariance scaled by
the residuals), and once more with n fixed at the 2-D theory's 1.5 (Choi, Kudrolli and
Bazant 2005 measured 1.5 in a quasi-2-D silo). Writes a markdown table and a figure.

    python benchmarks/bench_beverloo.py model-silo-concentric --out out/beverloo \
        --md docs/beverloo.md
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def beverloo(D, C, k, n, d=1.0):
    return C * math.sqrt(9.81) * np.clip(D - k * d, 1e-9, None) ** n


def fit(widths_m, rates, d):
    """((C, k, n), standard errors) with n free, and ((C, k), errors) with n = 1.5."""
    D, W = np.asarray(widths_m, float), np.asarray(rates, float)
    p, cov = curve_fit(
        lambda D_, C, k, n: beverloo(D_, C, k, n, d),
        D,
        W,
        p0=(0.5, 1.5, 1.5),
        bounds=([0, 0, 0.5], [10, 6, 3]),
    )
    p15, cov15 = curve_fit(
        lambda D_, C, k: beverloo(D_, C, k, 1.5, d), D, W, p0=(0.5, 1.5), bounds=([0, 0], [10, 6])
    )
    return (p, np.sqrt(np.diag(cov))), (p15, np.sqrt(np.diag(cov15)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="shipped scenario name or TOML file")
    ap.add_argument("--widths-d", default="6,8,10,12,14", help="outlet widths [mean diameters]")
    ap.add_argument("--seeds", default="1,2")
    ap.add_argument("--fill-m", type=float, default=0.3, help="shallow fill height [m]")
    ap.add_argument("--time-limit-s", type=float, default=10.0)
    ap.add_argument("--out", default="out/beverloo")
    ap.add_argument("--md", default=None, help="also write the table to this markdown file")
    ap.add_argument("--scheduler", default=None)
    args = ap.parse_args(argv)

    from silo_io.scenario_toml import builtin_text, parse_scenario

    path = Path(args.scenario)
    base = path.read_text() if path.is_file() else builtin_text(args.scenario)
    d = parse_scenario(base).material.diameter_m
    out = Path(args.out)
    widths = [float(w) * d for w in args.widths_d.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]
    rows = _run_points(base, widths, seeds, args, out)
    D = np.array([r[0] for r in rows])
    W = np.array([r[2].rate_m2_per_s for r in rows])
    jam = [bool(r[2].jammed) for r in rows]
    ok = np.isfinite(W) & ~np.array(jam)
    (p, se), (p15, se15) = fit(D[ok], W[ok], d)
    lines = [
        f"Beverloo law on `{args.scenario}` (d = {1000 * d:.1f} mm, fill {args.fill_m} m, "
        f"seeds {seeds}); bulk rate W [m^2/s] per run:",
        "",
        "| outlet [d] | outlet [mm] | " + " | ".join(f"seed {s}" for s in seeds) + " |",
        "|---|---|" + "---|" * len(seeds),
    ]
    for Dw in widths:
        cells = [
            f"{r[2].rate_m2_per_s:.4f}{' (jam)' if r[2].jammed else ''}" for r in rows if r[0] == Dw
        ]
        lines.append(f"| {Dw / d:.0f} | {1000 * Dw:.0f} | " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Fit W = C sqrt(g) (D - k d)^n, all free: **n = {p[2]:.2f} ± {se[2]:.2f}**, "
        f"k = {p[1]:.2f} ± {se[1]:.2f}, C = {p[0]:.3f} ± {se[0]:.3f} (2-D theory and Choi "
        f"et al. 2005: n = 1.5). With n fixed at 1.5: k = {p15[1]:.2f} ± {se15[1]:.2f}, "
        f"C = {p15[0]:.3f} ± {se15[0]:.3f}. Jammed runs left out: {sum(jam)}.",
        "",
    ]
    _figure(D, W, jam, d, p, p15, out / "beverloo.png")
    _write(out, d, D, W, jam, p, se, p15, se15, "\n".join(lines) + "\n", args.md)
    return 0


def _run_points(base: str, widths, seeds, args, out: Path) -> list:
    """Every (outlet width, seed) run on Dask (cached by content hash): (D [m], seed, the
    run's :class:`~analysis.validation.regime.Regime`) each."""
    from silo.calibration import apply_overrides, run_point
    from silo.validation import client_for, progress_loop, run_key
    from silo_io.scenario_toml import parse_scenario

    client, cluster = client_for(args.scheduler)
    jobs, futs, dirs = [], {}, {}
    try:
        for D in widths:
            text = apply_overrides(
                base,
                [
                    ("geometry.outlet_width_m", round(D, 6)),
                    ("geometry.outlet_position", "concentric"),
                    ("filling.fill_height_m", args.fill_m),
                    ("discharge.time_limit_s", args.time_limit_s),
                ],
            )
            for s in seeds:
                key = run_key(parse_scenario(text), s)
                f = client.submit(run_point, text, s, str(out / "runs" / key), None, pure=False)
                futs[f], dirs[key] = key, str(out / "runs" / key)
                jobs.append((D, s, f))
        progress_loop(futs, dirs, quiet=not sys.stderr.isatty())
        return [(D, s, f.result()) for D, s, f in jobs]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _write(out: Path, d, D, W, jam, p, se, p15, se15, text: str, md) -> None:
    """The fit as JSON, the table on stdout and, with ``md``, as the docs page with its
    figure."""
    (out / "beverloo.json").write_text(
        json.dumps(
            {
                "diameter_m": d,
                "widths_m": D.tolist(),
                "rates_m2_per_s": W.tolist(),
                "jammed": jam,
                "free": {"C": p[0], "k": p[1], "n": p[2], "se": se.tolist()},
                "n_1_5": {"C": p15[0], "k": p15[1], "se": se15.tolist()},
            },
            indent=1,
        )
    )
    print(text)
    if md:
        Path(md).parent.mkdir(parents=True, exist_ok=True)
        Path(md).write_text(
            "# Discharge: the 2-D Beverloo law on the calibrated material\n\n"
            "`python benchmarks/bench_beverloo.py` regenerates this page "
            "(`make beverloo`).\n\n" + text + "\n![Beverloo](validation/beverloo.png)\n"
        )
        fig_dst = Path(md).parent / "validation" / "beverloo.png"
        fig_dst.parent.mkdir(parents=True, exist_ok=True)
        fig_dst.write_bytes((out / "beverloo.png").read_bytes())


def _figure(D, W, jam, d, p, p15, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.2))
    jam = np.array(jam)
    ax.plot(D[~jam] / d, W[~jam], "ko", label="runs")
    if jam.any():
        ax.plot(D[jam] / d, W[jam], "rx", label="jammed")
    x = np.linspace(D.min(), D.max(), 100)
    ax.plot(x / d, beverloo(x, *p, d=d), "C0-", label=f"n = {p[2]:.2f} (free)")
    ax.plot(x / d, beverloo(x, p15[0], p15[1], 1.5, d=d), "C1--", label="n = 1.5")
    ax.set_xlabel("outlet width D / d")
    ax.set_ylabel("bulk discharge rate W [m^2/s]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
