"""The Bayesian inversion scored on a synthetic experiment (analysis.validation.posterior_score):
its bands against the simulator's B(z) and truth FCB, and the pooled coverage of the scorecard."""

from dataclasses import replace

import numpy as np
import pytest

from analysis.validation.ensemble import aggregate
from analysis.validation.posterior_score import PosteriorScore, score_posterior
from analysis.validation.records import (
    DilationScore,
    EarlyScores,
    FcbScores,
    InverseScore,
    KinematicScore,
    RunScore,
)
from analysis.validation.synthetic import MeasurementModel, synthetic_table
from silo_io.residence_table import read_table
from silo_io.run_log import read_run


@pytest.fixture(scope="module")
def scored(tiny_run):
    out, _ = tiny_run
    log = read_run(out / "run.mcap", particles="first", fields=True)
    std = read_table(out / "residence_times.csv")
    table = synthetic_table(log, std.z_m, std.offset_m, test="tiny")
    table = MeasurementModel().apply(table, np.random.default_rng(1), None)
    # a short chain: the test checks the bookkeeping against the truth, not convergence
    return log, table, score_posterior(table, log, walkers=8, steps=24, burn=8, seed=3)


def test_B_rows_are_the_resolved_truth_rows_between_the_levels(scored):
    """The rows scored are exactly the summary's rows with |B| > 2 stderr inside the marker
    levels (B_truth's rule); each band holds its median and covered counts rows in the band."""
    log, table, r = scored
    kin = log.summary.kinematic_B
    z, B, se = (np.array(v, float) for v in (kin.z_m, kin.B_m, kin.stderr_m))
    zl = np.unique(table.z_m)
    want = np.isfinite(B) & (np.abs(B) > 2 * se) & (z >= zl.min()) & (z <= zl.max())
    rows = r.B_rows
    np.testing.assert_array_equal(rows.z_m, z[want])
    lo, hi, t = rows.lo_m, rows.hi_m, rows.truth_m
    assert r.error is None and r.B_n == want.sum() >= 3 and np.all(lo < hi)
    assert r.B_covered == int(((t >= lo) & (t <= hi)).sum())
    for name in ("B0_m", "B_growth_per_m", "top_layer_m", "discrepancy_s"):
        iv = getattr(r, name)
        assert iv.lo <= iv.median <= iv.hi
    # two sides at every level where the truth and the band both have a boundary
    assert 0 <= r.fcb_covered <= r.fcb_n <= 2 * len(zl)


def test_the_scorecard_pools_the_coverage_over_runs(scored):
    """aggregate() sums covered and n over runs (2 x one run here) and averages the medians."""
    _, _, r = scored
    base = RunScore(
        fcb=FcbScores(methods={}, truth={}, z_m=np.array([]), diameter_m=1.0, half_width_m=1.0),
        dilation=DilationScore(t_s=0.0, truth=np.nan),
        kinematic=KinematicScore(B_truth_m=np.nan),
        inverse=InverseScore(error="x"),
        inverse_early=EarlyScores(),
    )
    agg = aggregate(
        [
            replace(base, posterior=r),
            replace(base, posterior=r),
            replace(base, posterior=PosteriorScore(error="y")),
        ]
    )
    post = agg.posterior
    assert (post.B.covered, post.B.n) == (2 * r.B_covered, 2 * r.B_n)
    assert post.fcb.n == 2 * r.fcb_n and post.runs == 2 and post.errors == 1
    assert post.B0_m.mean == pytest.approx(r.B0_m.median)
    assert post.acceptance.mean == pytest.approx(r.acceptance) and 0 <= r.acceptance <= 1
