"""How far floating-point noise moves the stream-tube fan (issue 14 item 1; the measurement
behind ``docs/uncertainty.md``'s session-14 paragraph).

For each finished run: its synthetic experiment (measurement model off) scored by the fan
(:func:`analysis.validation.scorecard.score_inverse`) and the planar early-time FCB
(:func:`~analysis.validation.scorecard.score_inverse_early`) as given, then again with every
residence time multiplied by ``1 + eps`` for each ``--eps``. A fit whose answer is a function
of its data ends at the same cost and edges every time; one that stops where its trust region
collapses ends elsewhere. Prints, per copy, the fan's final cost, whether it converged, its
edge RMS error against the displacement truth [d], the mean width of its linearised 90 %
interval [d] (:meth:`~analysis.inverse.stream_tubes.StreamTubeFit.edge_interval`) and the
early FCB's RMS [d]. ``--tube-mean exact`` fits the fan with the exact flux mean across each
tube instead of five samples (:data:`~analysis.inverse.stream_tubes.TUBE_MEANS`);
``--planar-shares cosine`` with the thinner edge tubes of the fan before session 16
(:data:`~analysis.inverse.stream_tubes.PLANAR_SHARES`).

    python benchmarks/fan_jitter.py out/validation/tall-silo/runs/tall-silo-*-seed{1,2,3}
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from analysis.inverse.stream_tubes import PLANAR_SHARES, TUBE_MEANS
from analysis.validation.scorecard import (
    score_dilation,
    score_inverse,
    score_inverse_early,
)
from analysis.validation.synthetic import MeasurementModel
from silo.validation import build_table
from silo_io.run_log import read_run

EPS = (1e-15, -1e-15, 1e-13, 1e-11)


def jitter(
    run_dir: Path,
    eps=EPS,
    seed: int | None = None,
    tube_mean: str = "sampled",
    planar_shares: str = "equal",
) -> list[tuple]:
    """(eps, cost, converged, edge RMS [d], interval width [d], early-time RMS [d] by time)
    for the run as given (eps 0) and each perturbed copy; ``seed`` (the measurement model's)
    defaults to the one the validation cache's directory name ends with."""
    seed = int(run_dir.name.rsplit("seed", 1)[1]) if seed is None else seed
    log = read_run(run_dir / "run.mcap", particles="first", fields=True)
    table = build_table(str(run_dir), MeasurementModel(), seed)
    rows = []
    for e in (0.0, *eps):
        t = table.select(np.ones(len(table), bool))  # a copy
        t.residence_s[:] = table.residence_s * (1 + e)
        inv = score_inverse(t, log, tube_mean=tube_mean, planar_shares=planar_shares)
        dil = score_dilation(t, log)
        psi = dil.for_early_fcb  # what score_run gives it
        early = score_inverse_early(t, log, psi)
        nan = float("nan")
        edge = inv.fcb["displacement"] if inv.fcb else None
        rms, width = (edge.rms_d, edge.interval_width_d) if edge else (nan, nan)
        at = {k: s.fcb["displacement"].rms_d for k, s in early.at.items() if s.fcb}
        rows.append((e, inv.cost, inv.converged, rms, width, at))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="finished run directories")
    ap.add_argument("--eps", type=float, nargs="*", default=list(EPS))
    ap.add_argument(
        "--tube-mean",
        choices=TUBE_MEANS,
        default="sampled",
        help="the fan's average across a tube (fit_stream_tubes; default sampled)",
    )
    ap.add_argument(
        "--planar-shares",
        choices=PLANAR_SHARES,
        default="equal",
        help="a planar fan's flux shares (fit_stream_tubes; default equal)",
    )
    a = ap.parse_args(argv)
    print(
        "| run | eps | fan cost | converged | fan edge RMS [d] | interval width [d] "
        "| early-time FCB RMS [d] |"
    )
    print("|---|---|---|---|---|---|---|")
    for d in a.runs:
        kw = dict(tube_mean=a.tube_mean, planar_shares=a.planar_shares)
        for e, cost, ok, rms, width, at in jitter(d, a.eps, **kw):
            early = ", ".join(f"{k} {v:.2f}" for k, v in at.items())
            print(
                f"| {d.name} | {e:+.0e} | {cost:.4f} | {ok} | {rms:.2f} | {width:.2f} | {early} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
