"""The validation scorecard's sections rendered from the aggregate alone (issue 13 item 4): the
FCB and the models' tables change their text when the aggregate they are given changes, and
the aggregate's JSON keeps the field names docs/validation.md's tables read back."""

import dataclasses
import json

import numpy as np

from analysis.report.tools import Report
from analysis.report.validation import render_fcb_scores, render_model_scores
from analysis.validation.ensemble import (
    Aggregate,
    LevelErrors,
    MethodAggregate,
    PooledCoverage,
    Stats,
)
from silo_io.mcap_contract import FCB_DEFINITIONS, jsonable

NONE = Stats(float("nan"), float("nan"), 0)


def _aggregate(jump_rms_d=4.2, B_fit_m=0.012, degenerate=0) -> Aggregate:
    """A made-up aggregate of two runs: the jump rule's FCB and the models' headline numbers."""
    m = MethodAggregate(
        rms_d=Stats(jump_rms_d, 0.5, 2),
        rms_half_width=Stats(0.12, 0.01, 2),
        bias_d=Stats(-1.5, 0.2, 2),
        answered=Stats(0.9, 0.0, 2),
        interval_width_d=Stats(3.0, 0.1, 2),
        coverage=PooledCoverage(9, 10, 0.9, "bracketing rings"),
    )
    level = LevelErrors(
        z_m=np.array([0.1, 0.1]),
        side=["left", "right"],
        mean_d=np.array([-1.0, 2.0]),
        sd_d=np.array([0.5, 0.5]),
        mean_half_width=np.array([-0.03, 0.06]),
        n=np.array([2, 2]),
    )
    return aggregate_with(
        fcb={"jump rule": {d: m for d in FCB_DEFINITIONS}},
        fcb_per_level={"jump rule": {d: level for d in FCB_DEFINITIONS}},
        B_fit_m=Stats(B_fit_m, 0.001, 2),
        B_truth_m=Stats(0.010, 0.0005, 2),
        inverse_speed_rel_rms=Stats(0.2, 0.05, 2),
        inverse_degenerate_runs=degenerate,
        B_coverage={"engineering-model fit": PooledCoverage(1, 2, 0.5, "95 %")},
    )


def aggregate_with(**fields) -> Aggregate:
    """An Aggregate with the given fields; every other required one a Stats of no values
    (a renderer that reads it shows "-")."""
    rest = {
        f.name: NONE
        for f in dataclasses.fields(Aggregate)
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    }
    return Aggregate(**(rest | fields))


def _text(render, *args, tmp_path) -> str:
    rep = Report(tmp_path, "t")
    render(rep, *args)
    return "\n".join(rep.md)


def test_the_fcb_section_reads_the_aggregate(tmp_path):
    base = _text(render_fcb_scores, _aggregate(), tmp_path=tmp_path)
    assert (
        "| jump rule | displacement | 4.2 ± 0.5 | 0.12 ± 0.01 | -1.5 ± 0.2 | 0.90 ± 0.00 |" in base
    )
    assert "| jump rule | bracketing rings | displacement | 0.90 (9/10) | 3.0 ± 0.1 | yes |" in base
    assert "| 0.100 | left | -1.0 ± 0.5 |" in base
    moved = _text(render_fcb_scores, _aggregate(jump_rms_d=7.7), tmp_path=tmp_path)
    assert "| jump rule | displacement | 7.7 ± 0.5 |" in moved and "4.2 ± 0.5" not in moved


def test_the_models_section_reads_the_aggregate(tmp_path):
    base = _text(render_model_scores, _aggregate(), 2, tmp_path=tmp_path)
    assert "| B, engineering-model fit [mm] | 12.0 ± 1.0 | 10.0 ± 0.5 |" in base
    # the B interval's coverage over the runs; the centre line's was not scored
    assert "| 10.0 ± 0.5 | - (relative) | 1 of 2 (0.50) |" in base
    assert "| B, centre-line method [mm] | - | 10.0 ± 0.5 | - (relative) | - |" in base
    assert "fans degenerate" not in base
    moved = _text(
        render_model_scores, _aggregate(B_fit_m=0.015, degenerate=1), 2, tmp_path=tmp_path
    )
    assert "| B, engineering-model fit [mm] | 15.0 ± 1.0 |" in moved
    assert "(1 of 2 fans degenerate" in moved


def test_the_aggregate_json_keeps_the_names_the_combined_scorecard_reads():
    card = json.loads(json.dumps(jsonable(_aggregate())))
    st = card["fcb"]["jump rule"]["displacement"]
    assert st["rms_d"] == {"mean": 4.2, "sd": 0.5, "n": 2}
    assert st["coverage"]["share"] == 0.9 and card["B_fit_m"]["mean"] == 0.012
    assert card["inverse_fcb"] is None and card["posterior"] is None  # read as "none"
