"""The scoreboard over repeats (analysis.validation.ensemble): sample statistics, coverage
pooled over runs, per-level errors over runs that lack a level, and the JSON the scorecard
keeps (the aggregate's field names are what docs/validation.md's tables read back)."""

import json
import math

import numpy as np
import pytest

from analysis.validation.ensemble import (
    Stats,
    estimate_coverage,
    per_level,
    pooled_coverage,
    stats,
)
from analysis.validation.records import FcbError, FcbScores, RunScore
from silo_io.mcap_contract import jsonable


def _err(errors_m, z_m, covered=0, n=0) -> FcbError:
    e = np.asarray(errors_m, float)
    return FcbError(
        error_m=e,
        estimate_m=np.abs(e),
        z_m=np.asarray(z_m, float),
        side=["right"] * len(e),
        rms_d=float(np.sqrt(np.nanmean(e**2))),
        rms_half_width=math.nan,
        bias_d=math.nan,
        answered=1.0,
        interval="bootstrap 90 %",
        covered=covered,
        covered_n=n,
        coverage=covered / n if n else math.nan,
        interval_width_d=math.nan,
    )


def _run(err: FcbError, d=0.01, half=0.5) -> RunScore:
    return RunScore(
        fcb=FcbScores({"m": {"displacement": err}}, {}, err.z_m, diameter_m=d, half_width_m=half)
    )


def test_stats_leave_out_missing_values():
    s = stats([1.0, None, 3.0, float("nan")])
    assert (s.mean, s.n) == (2.0, 2) and s.sd == pytest.approx(math.sqrt(2))
    one = stats([5.0])
    assert one.mean == 5.0 and math.isnan(one.sd) and one.n == 1
    # the scorecard JSON writes NaN as null: read back, it is NaN again
    back = Stats.from_dict(json.loads(json.dumps(jsonable(one))))
    assert back.mean == 5.0 and math.isnan(back.sd)


def test_coverage_is_pooled_over_levels_and_runs_not_averaged():
    # 1 of 1 and 1 of 3: pooled 2 of 4 = 0.5 (the mean of the shares would be 0.67)
    c = pooled_coverage([_err([0.0], [0.1], 1, 1), _err([0.0] * 3, [0.1, 0.2, 0.3], 1, 3)])
    assert (c.covered, c.n, c.share, c.interval) == (2, 4, 0.5, "bootstrap 90 %")


def test_an_estimate_is_covered_when_the_truth_lies_within_its_half_width():
    # B = 10, 12, 9 mm +- 1 mm against a truth of 11 mm: the first (|10 - 11| = 1, on the
    # edge) and the second are covered, the third (2 mm off) not; a run without a half width
    # (a fit that failed) is not counted
    c = estimate_coverage([10.0, 12.0, 9.0, 11.0], [1.0, 1.0, 1.0, None], [11.0] * 4, "95 %")
    assert (c.covered, c.n, c.interval) == (2, 3, "95 %")
    assert c.share == pytest.approx(2 / 3, rel=1e-12)
    none = estimate_coverage([math.nan], [1.0], [1.0], "95 %")
    assert none.n == 0 and math.isnan(none.share)


def test_per_level_errors_over_runs_that_lack_a_level():
    # run 1 has levels 0.1 and 0.2; run 2 only 0.1 (its upper level above its surface)
    runs = [_run(_err([0.01, 0.03], [0.1, 0.2])), _run(_err([0.03], [0.1]))]
    e = per_level(runs, ["m"])["m"]["displacement"]
    np.testing.assert_allclose(e.z_m, [0.1, 0.2])
    np.testing.assert_array_equal(e.n, [2, 1])
    # mean over the runs in particle diameters (d = 10 mm); one run: no spread
    np.testing.assert_allclose(e.mean_d, [2.0, 3.0])
    assert e.sd_d[0] == pytest.approx(math.sqrt(2)) and math.isnan(e.sd_d[1])
    np.testing.assert_allclose(e.mean_half_width, [0.04, 0.06])
