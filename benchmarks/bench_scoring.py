"""Benchmark of scoring one synthetic experiment (issue 14 item 6): wall time of every part of
:func:`silo.validation.score` on one finished run, best of ``--repeat``.

The run is simulated once into ``--cache`` (the validation's content-hash cache, so a rerun
reads it back) unless ``--run-dir`` names a finished one. The parts: reading the log, building
the synthetic experiment, the three FCB rules and the stream-tube fan
(``score_fcb_methods``), the dilation, the engineering-model fit (``score_kinematic``), the
stream tubes and paths (``score_inverse``), the planar time-dependent FCB
(``score_inverse_early``).

    python benchmarks/bench_scoring.py tiny model-silo-shallow --out docs/performance_scoring.md
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path


def _run_dir(name: str, cache: Path) -> Path:
    from silo.validation import run_key, simulate
    from silo_io.scenario_toml import builtin_text, parse_scenario

    text = builtin_text(name)
    d = cache / run_key(parse_scenario(text), 1)
    simulate(text, 1, str(d))
    return d


def time_parts(run_dir: Path, repeat: int) -> list[tuple[str, float]]:
    from analysis.validation import scorecard as sc
    from analysis.validation.synthetic import MeasurementModel
    from silo.validation import build_table
    from silo_io.run_log import read_run

    best: dict[str, float] = {}

    def clock(name, fn, *args, **kw):
        t0 = time.perf_counter()
        out = fn(*args, **kw)
        best[name] = min(best.get(name, float("inf")), time.perf_counter() - t0)
        return out

    for _ in range(repeat):
        log = clock("read the log", read_run, run_dir / "run.mcap", particles="first", fields=True)
        table = clock("synthetic experiment", build_table, str(run_dir), MeasurementModel(), 1)
        clock("FCB rules and fan", sc.score_fcb_methods, table, log)
        dil = clock("dilation", sc.score_dilation, table, log)
        clock("engineering-model fit", sc.score_kinematic, table, log)
        clock("stream tubes and paths", sc.score_inverse, table, log)
        psi = dil.for_early_fcb  # what score_run gives it
        clock("planar time-dependent FCB", sc.score_inverse_early, table, log, psi)
    return list(best.items())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=["tiny"])
    ap.add_argument("--run-dir", type=Path, help="a finished run to score instead")
    ap.add_argument("--cache", type=Path, default=Path("out/bench_scoring"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path)
    a = ap.parse_args(argv)
    runs = [a.run_dir] if a.run_dir else [_run_dir(n, a.cache) for n in a.scenarios]
    cols = [[p, t] for p, t in time_parts(runs[0], a.repeat)]
    for d in runs[1:]:
        for row, (_, t) in zip(cols, time_parts(d, a.repeat)):
            row.append(t)
    lines = [
        f"Machine: {platform.processor() or platform.machine()}, Python "
        f"{platform.python_version()}; best of {a.repeat}, seed 1, measurement model off.",
        "",
        "| part [s] | " + " | ".join(d.name for d in runs) + " |",
        "|---|" + "---|" * len(runs),
    ]
    lines += [f"| {r[0]} | " + " | ".join(f"{t:.2f}" for t in r[1:]) + " |" for r in cols]
    totals = [sum(r[i] for r in cols) for i in range(1, len(runs) + 1)]
    lines.append("| **total** | " + " | ".join(f"**{t:.2f}**" for t in totals) + " |")
    text = "\n".join(lines) + "\n"
    if a.out:
        a.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
