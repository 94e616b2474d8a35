"""`silo validate` on the tiny scenario through a Dask LocalCluster (issue 6, item 6).

Tolerances come from the tiny scenario's scorecard (2-3 repeats, seeds 1-3, measured during
development; docs/validation.md has the current one), with margin for other seeds:

| quantity | measured | asserted |
|---|---|---|
| inverted-V FCB, RMS against the displacement truth | 2.1-2.4 d | < 4 d |
| jump-rule FCB, same | 2.7-2.8 d | < 4.5 d |
| CoV-peak FCB (pooled), same | 5.1-6.9 d | < 9 d |
| dilation by (3.11), absolute error | 0.02-0.05 | < 0.08 |
| engineering model, residence-time RMS / discharge time | 0.08-0.10 | < 0.15 |
| stream tubes, RMS of the speeds a third of the way up / peak truth speed | 0.14 | < 0.3 |

(Since the analysis takes the rate from the discharge record, the model RMS share went from
0.08 to 0.10 and the dilation error from 0.02-0.05 to 0.04; the rest did not move.)

Known failure, marked: B from the tracers is 55-60 % below the B the simulator measures in
its velocity field. The tiny bed flows almost everywhere and its measured B(z) grows with
height (8 to 52 mm); one constant fitted to the times is not that B.
"""

import json

import numpy as np
import pytest

from silo.validation import validate


@pytest.fixture(scope="module")
def scorecard(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate")
    path = validate("tiny", 2, out, quiet=True)
    return out, json.loads((out / "scorecard.json").read_text()), path


def test_outputs_and_dask(scorecard):
    out, card, md = scorecard
    assert md.exists() and "FCB: RMS error" in md.read_text()
    for png in ("fcb_over_flow.png", "residence_field.png", "fcb_errors.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    assert len(card["runs"]) == 2 and card["timing"]["workers"] >= 1
    assert card["adaptive"] is not None and len(card["adaptive"]["points_z_m"]) > 0
    # the bound on adaptive seeding: the run after the pilot read on 2x and 4x templates
    assert set(card["adaptive"]["dense"]) == {"2", "4"} and card["adaptive"]["runs"] == 1
    assert "4x markers [d] (answered)" in md.read_text()
    # run 2 the pilot in turn, read on run 1: two pilots' gains, the pairs' gain beside them
    gains = card["adaptive"]["pilot_gain"]["inverted V / displacement"]
    assert len(gains) == 2 and gains[0] == card["adaptive"]["gain"]["inverted V / displacement"]
    assert "gain, each run the pilot" in md.read_text()


def test_synthetic_experiment_files(scorecard):
    """Each run's synthetic experiment is on disk in the form of a real test; its discharge
    record ends at the volume of the exits (conservation: discharged area over the fill's
    packing fraction, from the run's summary, to 1e-9) and it has one surface profile a frame."""
    from silo_io.experiment_files import read_experiment
    from silo_io.run_log import read_run

    out, card, _ = scorecard
    for run in sorted((out / "runs").iterdir()):
        exp = read_experiment(out / "experiments" / run.name)
        summary = json.loads((run / "summary.json").read_text())
        assert (
            len(exp.table) > 0
            and exp.table.experiment.discharge_time_s == summary["discharge_time_s"]
        )
        assert exp.discharge_t_s[-1] >= summary["discharge_time_s"]
        assert len(exp.surface) > 10 and exp.discharge_volume_m3[0] == 0.0
        assert np.all(np.diff(exp.discharge_volume_m3) >= 0)
        log = read_run(run / "run.mcap", particles=False, fields=False)
        frames = [r for r in log.discharge if r["t_s"] <= exp.discharge_t_s[-1] + 1e-9]
        assert len(exp.surface) == len(log.surface)
        assert exp.discharge_volume_m3[-1] == pytest.approx(
            frames[-1]["discharged_area_m2"] / summary["packing_fraction_initial"], rel=1e-9
        )


def test_finished_runs_are_reused(scorecard):
    out, card, _ = scorecard
    runs = sorted((out / "runs").iterdir())
    before = {r: (r / "run.mcap").stat().st_mtime for r in runs}
    validate("tiny", 2, out, quiet=True, adaptive=False)
    assert {r: (r / "run.mcap").stat().st_mtime for r in runs} == before


def test_methods_recover_the_truth(scorecard):
    _, card, _ = scorecard
    a = card["aggregate"]
    assert a["fcb"]["inverted V"]["displacement"]["rms_d"]["mean"] < 4
    assert a["fcb"]["jump rule"]["displacement"]["rms_d"]["mean"] < 4.5
    assert a["fcb"]["CoV peak"]["displacement"]["rms_d"]["mean"] < 9
    assert abs(a["dilation_error"]["mean"]) < 0.08
    assert a["rms_share"]["mean"] < 0.15
    assert a["inverse_speed_rel_rms"]["mean"] < 0.3


@pytest.mark.xfail(
    strict=True,
    reason="tiny bed: B(z) measured in the flow grows 8-52 mm with "
    "height; the one B fitted to the residence times is 55-60 % below its median",
)
def test_B_from_tracers_matches_the_measured_B(scorecard):
    _, card, _ = scorecard
    assert abs(card["aggregate"]["B_fit_rel_error"]["mean"]) < 0.25


def test_the_pooled_cov_peak_computed_once_scores_as_per_run(scorecard):
    """Issue 14 item 6 (fewer redundant fits): the pooled CoV peak and its bootstrap interval,
    computed once (``pooled_cov_peak``) and scored against a run (``score_cov_peak``), give
    that run exactly the errors and coverage it got when each run recomputed them."""
    import dataclasses

    from analysis.validation.fcb_scores import pooled_cov_peak, score_cov_peak
    from analysis.validation.scorecard import score_fcb_methods
    from silo.validation import build_table
    from silo_io.residence_table import ResidenceTable
    from silo_io.run_log import read_run

    out, _, _ = scorecard
    runs = _by_seed(out)
    tables = [build_table(str(r), _measurement(), s) for s, r in runs.items()]
    runs = list(runs.values())
    pooled = ResidenceTable.concat(tables)
    log = read_run(runs[0] / "run.mcap", particles="first", fields=False)
    per_run = score_fcb_methods(tables[0], log, pooled).methods["CoV peak"]
    once = score_cov_peak(tables[0], log, pooled_cov_peak(pooled))
    assert per_run.keys() == once.keys()
    for name in per_run:
        a, b = dataclasses.asdict(per_run[name]), dataclasses.asdict(once[name])
        np.testing.assert_equal(a, b)


def _by_seed(out) -> dict:
    """The validation's runs, seed -> folder (``<name>-<hash>-seed<N>``)."""
    runs = {int(r.name.rsplit("seed", 1)[1]): r for r in (out / "runs").iterdir()}
    return dict(sorted(runs.items()))


def _measurement():
    from analysis.validation.synthetic import MeasurementModel

    return MeasurementModel()


def test_a_run_is_scored_while_another_still_simulates(scorecard, monkeypatch):
    """The validation's task graph: a run's experiment, scores and regime wait on its own
    simulation only. Run 2's 'simulation' is held on an event; run 1's tasks finish first.
    (The scoring is a stand-in that names its run: the graph is under test, not the scores.)"""
    from distributed import Client, Event

    import silo.validation as v

    monkeypatch.setattr(v, "score", lambda d, *args: ("scored", d, args))
    out, _, _ = scorecard
    runs = {r.name: str(r) for r in _by_seed(out).values()}
    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as c:
        hold = Event("hold-run-2", client=c)
        sims = [c.submit(lambda: "reused", pure=False), c.submit(hold.wait, pure=False)]
        tables, scores, regimes = v._submit_per_run(
            c, sims, runs, [1, 2], _measurement(), out / "pipelined", (False, 0)
        )
        d1, d2 = runs.values()
        assert scores[0].result(timeout=60) == (
            "scored",
            d1,
            (_measurement(), 1, None, None, False, 0),
        )
        assert len(tables[0].result(timeout=60).residence_s) > 0
        assert regimes[0].result(timeout=60) is not None
        assert not sims[1].done() and not scores[1].done() and not tables[1].done()
        hold.set()
        assert scores[1].result(timeout=60)[:2] == ("scored", d2)


def test_a_rescored_validation_checks_clean_against_the_docs_it_wrote(scorecard, tmp_path):
    """silo validate NAME --docs FILE --check on the same finished runs: the scoring is
    deterministic, so the section it would write is the one the first validation wrote (exit
    0, nothing written); a score edited in the scenario's section of the file is found (1,
    the file untouched)."""
    import shutil

    from silo.cli import main
    from silo.commands import _check_docs
    from silo.validation_docs import write_docs

    out, _, _ = scorecard
    mine = tmp_path / "v"
    shutil.copytree(out / "runs", mine / "runs")
    opts = ["validate", "tiny", "--repeats", "2", "--out", str(mine), "--no-adaptive", "--quiet"]
    assert main(opts) == 0
    docs = tmp_path / "docs" / "validation.md"
    docs.parent.mkdir()
    write_docs([mine / "scorecard.md"], docs)
    assert main([*opts, "--docs", str(docs), "--check"]) == 0
    text = docs.read_text()
    section = text.index("## Validation scorecard: tiny")  # the ledger above is not its part
    row = next(x for x in text[section:].splitlines() if x.startswith("| inverted V |"))
    edited = text[:section] + text[section:].replace(row, row + " 99.9 |", 1)
    docs.write_text(edited)
    assert _check_docs(mine / "scorecard.md", docs) == 1  # the same check, without rescoring
    assert docs.read_text() == edited
