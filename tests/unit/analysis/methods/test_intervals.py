"""FCB intervals and their coverage (issue 14 items 2 and 4, analysis.methods.intervals)."""

import math

import numpy as np
import pytest

from analysis.methods.fcb_jump import jump_rule
from analysis.methods.intervals import FcbInterval, coverage, fcb_interval
from silo_io.experiment import Experiment
from silo_io.residence_table import ResidenceTable, geometry_dict


def _step_table(edge_m: float, rings=(0.0, 0.02, 0.04, 0.06, 0.08, 0.1)):
    """Markers on rings both sides of the axis at one level: fast inside ``edge_m``, slow
    outside (a sharp FCB between two rings)."""
    rows, k = [], 0
    for side in (-1, 1):
        for r in rings:
            if side < 0 and r == 0:
                continue
            k += 1
            rows.append(
                {
                    "test": "A",
                    "level": 1,
                    "z_m": 0.1,
                    "offset_m": side * r,
                    "tracer": k,
                    "residence_s": 2.0 if r < edge_m else 9.0,
                }
            )
    return ResidenceTable.from_rows(
        rows,
        geometry=geometry_dict("planar", width_m=0.3, outlet_centre_m=0.15),
        experiment=Experiment(discharge_time_s=10.0),
    )


def test_the_jump_rule_states_its_bracketing_rings():
    """An FCB at 50 mm between rings at 40 and 60 mm: the interval is [40, 60] mm each side."""
    iv = fcb_interval(jump_rule(_step_table(0.05), 10.0))
    assert iv.how == "bracketing rings"
    for b in ("left", "right"):
        np.testing.assert_allclose([iv.lo_m[b][0], iv.hi_m[b][0]], [0.04, 0.06], atol=1e-12)


@pytest.mark.parametrize("truth, covered", [(0.05, 2), (0.045, 2), (0.07, 0), (0.03, 0)])
def test_coverage_counts_truths_inside_the_interval(truth, covered):
    iv = fcb_interval(jump_rule(_step_table(0.05), 10.0))
    c = coverage(iv, {"left": np.array([-truth]), "right": np.array([truth])})
    assert (c.covered, c.n) == (covered, 2)
    assert c.coverage == covered / 2 and c.width_m == pytest.approx(0.02)


def test_coverage_skips_levels_without_an_interval_or_a_truth():
    iv = FcbInterval(
        np.array([0.1, 0.2]), {"r": np.array([0.01, np.nan])}, {"r": np.array([0.03, 0.05])}, "test"
    )
    c = coverage(iv, {"r": np.array([0.02, 0.04])})
    assert (c.covered, c.n) == (1, 1)
    c = coverage(iv, {"r": np.array([np.nan, 0.04])})
    assert c.n == 0 and math.isnan(c.coverage) and math.isnan(c.width_m)


def test_a_result_without_an_interval_states_none():
    class Fan:
        z_m, fcb_m = np.array([0.1]), {"left": np.array([0.05])}

    assert fcb_interval(Fan()) is None


def test_the_scorecard_table_reads_the_coverage_from_the_result(tmp_path):
    """The rendered row changes with the aggregate it is given (no number typed into prose)."""
    from analysis.report.tools import Report
    from analysis.report.validation import interval_table
    from analysis.validation.ensemble import MethodAggregate, PooledCoverage, Stats
    from tests.unit.analysis.report.test_validation_render import NONE, aggregate_with

    def agg(covered):
        c = PooledCoverage(covered, 20, covered / 20, "bracketing rings")
        m = MethodAggregate(NONE, NONE, NONE, NONE, Stats(3.0, 0.1, 2), c)
        fcb = {"jump rule": {d: m for d in ("displacement", "relative_speed", "absolute_speed")}}
        # the other headline numbers: none (the table reads only the FCB intervals)
        return aggregate_with(fcb=fcb, fcb_per_level={})

    texts = []
    for covered in (18, 5):
        rep = Report(tmp_path, "t")
        interval_table(rep, agg(covered))
        texts.append("\n".join(rep.md))
    assert "0.90 (18/20)" in texts[0] and "| yes |" in texts[0]
    assert "0.25 (5/20)" in texts[1] and "no (too narrow)" in texts[1]
    # the same 0.90, from an interval (3 d wide) at least the half width: said so
    for half_d, says in ((3.0, "| yes, wider than the half width |"), (3.1, "| yes |")):
        rep = Report(tmp_path, "t")
        interval_table(rep, agg(18), half_width_d=half_d)
        assert says in "\n".join(rep.md)


def _noisy_levels(seed: int, sd_s: float = 0.3):
    """Three levels, rings every 20 mm both sides, a sharp FCB at 50 mm, noisy times."""
    rng = np.random.default_rng(seed)
    rows, k = [], 0
    for lv, z in enumerate((0.1, 0.2, 0.3), start=1):
        for side in (-1, 1):
            for r in (0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.12):
                if side < 0 and r == 0:
                    continue
                k += 1
                t = (2.0 + 10 * z if r < 0.05 else 9.0 + 5 * z) + rng.normal(0, sd_s)
                rows.append(
                    {
                        "test": "A",
                        "level": lv,
                        "z_m": z,
                        "offset_m": side * r,
                        "tracer": k,
                        "residence_s": t,
                    }
                )
    return ResidenceTable.from_rows(
        rows,
        geometry=geometry_dict("planar", width_m=0.3, outlet_centre_m=0.15),
        experiment=Experiment(discharge_time_s=20.0),
    )


def test_the_bootstrap_interval_is_deterministic_and_holds_the_estimate():
    from analysis.methods.fcb_inverted_v import inverted_v
    from analysis.methods.intervals import bootstrap_interval

    table = _noisy_levels(1)
    a = bootstrap_interval(lambda t: inverted_v(t, 20.0), table, n_boot=60, seed=3)
    b = bootstrap_interval(lambda t: inverted_v(t, 20.0), table, n_boot=60, seed=3)
    est = inverted_v(table, 20.0)
    assert a.how == "bootstrap over markers, 90%"
    for br in ("left", "right"):
        np.testing.assert_array_equal(a.lo_m[br], b.lo_m[br])
        ok = np.isfinite(est.fcb_m[br])
        assert ok.all()
        assert np.all(a.lo_m[br][ok] <= np.abs(est.fcb_m[br][ok]) + 1e-12)
        assert np.all(a.hi_m[br][ok] >= np.abs(est.fcb_m[br][ok]) - 1e-12)
        # the truth (50 mm) lies inside at every level of this clean step
        assert np.all((a.lo_m[br] <= 0.05) & (a.hi_m[br] >= 0.05))


def test_the_bootstrap_widens_with_the_scatter_of_the_times():
    from analysis.methods.fcb_inverted_v import inverted_v
    from analysis.methods.intervals import bootstrap_interval

    def width(sd):
        iv = bootstrap_interval(lambda t: inverted_v(t, 20.0), _noisy_levels(2, sd), n_boot=60)
        return np.nanmean([iv.hi_m[b] - iv.lo_m[b] for b in ("left", "right")])

    assert width(4.0) > width(0.1)


def test_values_move_to_the_heights_that_match_and_nan_elsewhere():
    from analysis.core.tracer_groups import on_heights

    got = on_heights([1.0, 2.0, 3.0], [0.1, 0.2, 0.3], [0.3, 0.15, 0.1])
    np.testing.assert_array_equal(got[[0, 2]], [3.0, 1.0])
    assert math.isnan(got[1])
    assert np.isnan(on_heights([], [], [0.1])).all()


def test_the_bootstrap_skips_only_the_failures_it_is_told_are_no_answer():
    """A method that fails on resamples repeating a marker: with ``errors`` naming its
    exception those resamples are skipped (the interval comes from the rest); without, the
    failure propagates instead of passing silently."""
    from analysis.methods.fcb_inverted_v import inverted_v
    from analysis.methods.intervals import bootstrap_interval

    class NoAnswer(RuntimeError):
        pass

    calls = {"failed": 0}

    def picky(t):
        if len(set(t.tracer)) < 0.63 * len(t.tracer):  # about half the resamples
            calls["failed"] += 1
            raise NoAnswer("too many repeats")
        return inverted_v(t, 20.0)

    table = _noisy_levels(1)
    iv = bootstrap_interval(picky, table, n_boot=40, errors=(NoAnswer,))
    assert 0 < calls["failed"] < 40
    assert np.isfinite(iv.lo_m["left"]).any()
    with pytest.raises(NoAnswer):
        bootstrap_interval(picky, table, n_boot=40)


def test_a_given_estimate_is_used_not_recomputed_and_the_interval_is_the_same():
    """``estimate=``: the method runs on the resamples only (a fan refit saved); the interval
    is bit-identical to the one that computes the estimate itself."""
    from analysis.methods.fcb_inverted_v import inverted_v
    from analysis.methods.intervals import bootstrap_interval

    table = _noisy_levels(1)
    calls = {"n": 0}

    def counted(t):
        calls["n"] += 1
        return inverted_v(t, 20.0)

    own = bootstrap_interval(counted, table, n_boot=30, seed=1)
    assert calls["n"] == 31  # the estimate and 30 resamples
    calls["n"] = 0
    given = bootstrap_interval(counted, table, n_boot=30, seed=1, estimate=inverted_v(table, 20.0))
    assert calls["n"] == 30
    for br in ("left", "right"):
        np.testing.assert_array_equal(own.lo_m[br], given.lo_m[br])
        np.testing.assert_array_equal(own.hi_m[br], given.hi_m[br])
