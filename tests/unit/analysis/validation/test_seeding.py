"""Adaptive seeding scored (issue 14 item 5): the dense templates the bound is read from, the
gains and the bound computed from the scores, and the section rendered from the result alone
(issue 13 item 4: a perturbed result changes the text)."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from analysis.report.seeding import SEEDING_TARGET, render_seeding
from analysis.report.tools import Report
from analysis.validation.records import AdaptiveScores, FcbError, FcbScores, RunScore
from analysis.validation.seeding import DEFINITIONS, compare_seeding
from silo.validation import dense_points
from silo_io.mcap_contract import jsonable
from tests.unit.analysis.methods.test_intervals import _noisy_levels


def test_dense_points_hold_the_standard_template_and_fill_its_gaps():
    table = _noisy_levels(3, sd_s=0.5)
    for f in (1, 2, 4):
        z, s = dense_points(table, f)
        for lv in np.unique(table.level):
            std = np.sort(np.unique(table.offset_m[table.level == lv]))
            here = np.sort(s[np.isclose(z, table.z_m[table.level == lv][0])])
            assert len(here) == (len(std) - 1) * f + 1
            # every standard point is in it (to the 1 um the points are rounded to)
            assert np.all(np.min(np.abs(here[:, None] - std[None, :]), axis=0) < 1e-6)
            assert np.allclose(np.diff(here), np.median(np.diff(std)) / f, atol=2e-6)
    with pytest.raises(ValueError, match="factor"):
        dense_points(table, 0)


def _fcb(rms: dict, answered=1.0) -> RunScore:
    """One run's FCB scores with the given RMS [d] per method (every truth definition)."""
    nan, none = float("nan"), np.array([])
    err = {
        m: {
            defn: FcbError(
                error_m=none,
                estimate_m=none,
                z_m=none,
                side=[],
                rms_d=v,
                rms_half_width=nan,
                bias_d=nan,
                answered=answered,
                interval=None,
                covered=0,
                covered_n=0,
                coverage=nan,
                interval_width_d=nan,
            )
            for defn in DEFINITIONS
        }
        for m, v in rms.items()
    }
    return RunScore(fcb=FcbScores(err, {}, np.array([]), 1.0, 1.0))


def _comparison(adaptive_rms: float, dense_rms: float, answered: float = 1.0):
    """Standard RMS 10 d (runs 2-3; the pilot's 99 d must not count), adaptive and dense ones
    as given: the gains are then 1 - x / 10 exactly."""
    standard = [_fcb({"jump rule": 99.0, "inverted V": 99.0, "CoV peak": 99.0})] + [
        _fcb({"jump rule": 10.0, "inverted V": 10.0, "CoV peak": 10.0}) for _ in range(2)
    ]
    adaptive = AdaptiveScores(
        points=([0.1, 0.1], [-0.05, 0.05]),
        scores=[_fcb({"jump rule": adaptive_rms, "inverted V": 10.0, "CoV peak": 10.0}, answered)]
        * 2,
        dense={
            2: [_fcb({"jump rule": dense_rms, "inverted V": 12.0}, answered)] * 2,
            4: [_fcb({"jump rule": 9.0, "inverted V": 11.0})] * 2,
        },
    )
    return compare_seeding(standard, adaptive)


def test_gains_and_bound_against_the_standard_template_on_the_same_runs():
    c = _comparison(adaptive_rms=7.0, dense_rms=8.0)
    assert c.runs == 2
    assert c.gain["jump rule / displacement"] == pytest.approx(0.3)
    assert c.gain["inverted V / absolute_speed"] == pytest.approx(0.0)
    # the bound is the better of the two dense templates: 1 - 8/10, and for the inverted V
    # (both dense templates worse than the standard one) negative, 1 - 11/10
    assert c.bound["jump rule / relative_speed"] == pytest.approx(0.2)
    assert c.bound["inverted V / displacement"] == pytest.approx(-0.1)
    card = json.loads(json.dumps(jsonable(c)))  # the scorecard JSON's "adaptive" entry
    assert card["dense"]["4"]["jump rule"]["displacement"]["rms_d"]["mean"] == 9.0
    no_dense = compare_seeding(
        [_fcb({"jump rule": 10.0})] * 2,
        AdaptiveScores(points=([], []), scores=[_fcb({"jump rule": 5.0})]),
    )
    assert math.isnan(no_dense.bound["jump rule / displacement"]) and no_dense.dense == {}


def _rendered(c, tmp_path) -> str:
    rep = Report(tmp_path, "t")
    render_seeding(rep, c)
    return "\n".join(rep.md)


def test_the_section_reads_its_numbers_from_the_result(tmp_path):
    met = _rendered(_comparison(adaptive_rms=7.0, dense_rms=8.0), tmp_path)
    missed = _rendered(_comparison(adaptive_rms=9.0, dense_rms=9.5), tmp_path)
    assert "| +30 % |" in met and "| +10 % |" in missed
    # 3 of the 6 jump-rule and inverted-V cases (the jump rule's) reach the target, then none
    target = f"at least {100 * SEEDING_TARGET:.0f} %, answering as many level-sides"
    assert f"{target} as the standard one, in 3 of the 6" in met
    assert f"{target} as the standard one, in 0 of the 6" in missed
    assert "bound -10 to +20 %" in met and "bound -10 to +10 %" in missed
    assert "in 6 of the 6 with a dense template that answers as often" in met
    assert "2x and 4x as dense" in met
    # the CoV peak (pooled repeats) is not read on the dense templates: its cells say so
    assert "| CoV peak | displacement |" in met and "| +0 % | - | - | - |" in met


def test_a_template_that_answers_less_is_not_compared(tmp_path):
    """An adaptive or dense template answering at fewer level-sides (0.3 against 1.0) has an
    RMS over fewer levels: its gain is shown but flagged and not counted, and it gives no
    bound (the 4x template, answering as often, still does)."""
    c = _comparison(adaptive_rms=5.0, dense_rms=5.0, answered=0.3)
    assert c.gain["jump rule / displacement"] == pytest.approx(0.5)
    assert not c.comparable["jump rule / displacement"]
    assert c.bound["jump rule / displacement"] == pytest.approx(0.1)  # 4x: 1 - 9/10, not 2x
    text = _rendered(c, tmp_path)
    assert "| +50 % (fewer answers) |" in text
    assert "in 0 of the 6 jump-rule and inverted-V cases (6 answer fewer" in text


def test_every_run_the_pilot_in_turn(tmp_path):
    """Each pilot's gain against the standard template on the runs it was read on, and the
    gain over every (pilot, other run) pair from the means (issue 14 item 5: the spread over
    the repeats, not one pilot's luck). Standard RMS 10, 10, 20 d on runs 1-3; adaptive (jump
    rule): pilot 1 on runs 2, 3: 8, 16; pilot 2 on runs 1, 3: 12, 20; pilot 3 on runs 1, 2:
    10, 10. So the gains are 1 - 24/30, 1 - 32/30, 0, and over the six pairs 1 - 76/80."""

    def run(v, cov=True):
        return _fcb({"jump rule": v, "inverted V": 10.0} | ({"CoV peak": 10.0} if cov else {}))

    standard = [run(10.0), run(10.0), run(20.0)]
    adaptive = AdaptiveScores(
        points=([0.1], [0.0]),
        scores=[run(8.0), run(16.0)],
        rotated={2: [run(12.0, False), run(20.0, False)], 3: [run(10.0, False)] * 2},
    )
    c = compare_seeding(standard, adaptive)
    assert c.gain["jump rule / displacement"] == pytest.approx(0.2)
    assert c.pilot_gain["jump rule / displacement"] == pytest.approx([0.2, -1 / 15, 0.0])
    assert c.gain_all["jump rule / displacement"] == pytest.approx(0.05)
    assert c.gain_all["inverted V / absolute_speed"] == pytest.approx(0.0)
    assert "CoV peak / displacement" not in c.gain_all  # run 1's template only: not rotated
    text = _rendered(c, tmp_path)
    assert "| +5 % (+20, -7, +0) |" in text
    assert "With each of the 3 runs the pilot in turn" in text
    assert "reaches 25 % in 0 of the 6 cases; one pilot's gain ranges from -7 to +20 %" in text
    # one pilot only: no column, no sentence, and the pairs' gain is run 1's
    one = compare_seeding(standard, replace(adaptive, rotated={}))
    assert one.gain_all == one.gain and "each run the pilot" not in _rendered(one, tmp_path)
