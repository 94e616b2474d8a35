"""The coverage ledger (analysis.report.coverage, `silo coverage`; issue 14 item 4): every stated
interval of every scorecard in one table, one row per scenario, records, method and interval,
the scorecard over the most runs (then the newest) kept where two state the same interval."""

import json
import os

import pytest

from analysis.report.coverage import (
    BEGIN,
    END,
    calibrated_against,
    card_rows,
    ledger,
    records_label,
    render_matrix,
    replace_section,
)
from silo.cli import main


def _card(scenario="tiny", runs=3, inverted_v=(31, 40), timing=0.0, posterior=True):
    """A scorecard.json's content with the fields the ledger reads: the inverted V's
    bootstrap coverage against two truths, the posterior's, and each run's B with its
    95 % half width (B truth 20 mm: the first run's 19.5 +- 1 holds it, the others do not)."""
    cov = {
        "displacement": {
            "coverage": {
                "covered": inverted_v[0],
                "n": inverted_v[1],
                "share": 0.0,
                "interval": "bootstrap over markers, 90%",
            },
            "interval_width_d": {"mean": 6.4, "sd": 0.1, "n": runs},
        },
        "absolute_speed": {
            "coverage": {"covered": 12, "n": 40, "interval": "bootstrap over markers, 90%"},
            "interval_width_d": {"mean": 6.4, "sd": 0.1, "n": runs},
        },
    }
    kin = [
        {"B_truth_m": 0.020, "B_fit_m": B, "B_fit_ci95_m": 0.001, "B_centre_line_m": 0.01}
        for B in (0.0195, 0.017, 0.030)[:runs]
    ]
    post = {"B": {"covered": 48, "n": 68, "interval": "posterior 90 %"}} if posterior else None
    return {
        "scenario": scenario,
        "measurement": {"timing_sd_s": timing, "lost_fraction": 0.1 if timing else 0.0},
        "regime_number": {"mean": 0.86, "sd": 0.03, "n": runs},
        "aggregate": {"fcb": {"inverted V": cov}, "inverse_fcb": None, "posterior": post},
        "runs": [{"kinematic": k} for k in kin],
    }


def test_a_card_gives_a_row_per_method_and_interval_with_every_truth():
    rows = {r.method: r for r in card_rows(_card())}
    inv = rows["inverted V"]
    assert inv.covered == {"displacement": (31, 40), "absolute_speed": (12, 40)}
    assert inv.share("displacement") == pytest.approx(31 / 40, rel=1e-12)
    assert inv.width_d == 6.4 and inv.records == "perfect" and inv.runs == 3
    assert rows["posterior B(z)"].covered == {"B": (48, 68)}
    # B's interval from the runs: 19.5 +- 1 mm holds 20 mm, 17 and 30 mm do not
    assert rows["B, engineering-model fit"].covered == {"B": (1, 3)}
    # the centre line's half width was not recorded: no row rather than a zero
    assert "B, centre-line method" not in rows
    assert calibrated_against(inv) == "none"  # 0.78 and 0.30: below the band


def test_the_matrix_has_a_cell_per_scenario_with_the_shares_of_each_truth():
    low = _card("tiny")
    high = _card("tall-silo", inverted_v=(34, 40))
    high["regime_number"]["mean"] = 1.0
    lines = render_matrix(card_rows(low) + card_rows(high))
    assert lines[0] == "| method | interval | tiny | tall-silo |"  # by regime number
    # tiny 31/40 and 12/40; tall 34/40 (0.85, in the band: bold) and 12/40
    assert "| inverted V | bootstrap over markers, 90% | 0.78 / 0.30 | **0.85 / 0.30** |" in lines
    assert "| posterior B(z) | posterior 90 % | 0.71 | 0.71 |" in lines
    assert render_matrix(card_rows(low), records="timing 1 s, 10% lost") == []


def test_a_calibrated_interval_as_wide_as_the_half_width_is_marked():
    """The ledger's verdict and matrix say when an interval in the band is at least the silo's
    half width wide (from the card's regime record: 0.2 m / 10 mm = 20 d), as the scenario's
    own verdict does; the share alone still decides "calibrated"."""
    card = _card("tiny", inverted_v=(34, 40))  # 0.85: in the band
    card["regime"] = [{"half_width_m": 0.2, "diameter_m": 0.01}]
    for width, wide in ((20.0, True), (19.9, False)):
        for truth in ("displacement", "absolute_speed"):
            card["aggregate"]["fcb"]["inverted V"][truth]["interval_width_d"]["mean"] = width
        inv = next(r for r in card_rows(card) if r.method == "inverted V")
        assert inv.half_width_d == pytest.approx(20.0, rel=1e-12)
        says = "displacement; wider than the half width" if wide else "displacement"
        assert calibrated_against(inv) == says
        row = "| inverted V | bootstrap over markers, 90% | **0.85 / 0.30**" + (
            " †" if wide else ""
        )
        assert row + " |" in render_matrix([inv])
    # stored rows from before the half width was kept: not compared
    assert not card_rows(_card(inverted_v=(34, 40)))[0].wider_than_half_width


def test_the_records_name_the_measurement_model():
    assert records_label({"timing_sd_s": 0.0, "lost_fraction": 0.0}) == "perfect"
    assert records_label({"timing_sd_s": 0.24, "lost_fraction": 0.1}) == "timing 0.24 s, 10% lost"


def _write(path, card, mtime):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(card))
    os.utime(path, (mtime, mtime))
    return path


def test_the_most_runs_then_the_newest_scorecard_keeps_a_shared_row(tmp_path):
    three_old = _write(tmp_path / "a/scorecard.json", _card(inverted_v=(30, 40)), 1000)
    two_new = _write(tmp_path / "b/scorecard.json", _card(runs=2, inverted_v=(1, 40)), 3000)
    three_new = _write(tmp_path / "c/scorecard.json", _card(inverted_v=(35, 40)), 2000)
    measured = _write(tmp_path / "d/scorecard.json", _card(timing=0.03, inverted_v=(5, 40)), 500)
    rows = ledger([three_old, two_new, three_new, measured])
    inv = [r for r in rows if r.method == "inverted V"]
    assert [(r.records, r.covered["displacement"]) for r in inv] == [
        ("perfect", (35, 40)),  # three runs beat two; of the three-run cards the newer
        ("timing 0.03 s, 10% lost", (5, 40)),  # another measurement model: a row of its own
    ]


def test_a_scorecard_that_cannot_be_read_is_named_not_skipped(tmp_path):
    half = tmp_path / "x/scorecard.json"
    half.parent.mkdir()
    half.write_text('{"scenario": "tiny", "aggre')  # a write cut short
    with pytest.raises(ValueError, match=r"x/scorecard.json: expected a scorecard.json"):
        ledger([half])
    half.write_text('{"scenario": "tiny"}')
    with pytest.raises(ValueError, match="with an 'aggregate' object"):
        ledger([half])


def test_the_section_is_inserted_once_then_replaced():
    doc = "# Scorecard\n\n## Headline\n\ntext\n\n## Validation scorecard: tiny\n\nbody\n"
    first = replace_section(doc, [BEGIN, "ledger v1", END])
    assert first.index("ledger v1") < first.index("## Validation scorecard: tiny")
    second = replace_section(first, [BEGIN, "ledger v2", END])
    assert "ledger v1" not in second and second.count(BEGIN) == 1
    assert second.replace("ledger v2", "ledger v1") == first


def test_silo_coverage_writes_the_ledger_and_its_figure(tmp_path, capsys):
    _write(tmp_path / "val/tiny/scorecard.json", _card(), 1000)
    _write(tmp_path / "post/tall/scorecard.json", _card("tall-silo"), 1000)
    doc = tmp_path / "docs/validation.md"
    doc.parent.mkdir()
    doc.write_text("# Scorecard\n\n## Validation scorecard: tiny\n")
    assert (
        main(["coverage", str(tmp_path / "val"), str(tmp_path / "post"), "--docs", str(doc)]) == 0
    )
    text = doc.read_text()
    assert (
        "| tall-silo (0.86) | perfect | inverted V | bootstrap over markers, 90% | 0.78 (31/40) |"
        in text
    )
    assert (tmp_path / "docs/validation/coverage_ledger.png").stat().st_size > 10_000
    assert "](validation/coverage_ledger.png)" in text
    assert main(["coverage", str(tmp_path / "nowhere"), "--docs", str(doc)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        err[-1]
        == f"silo: error: {tmp_path / 'nowhere'}: no such directory; expected a validation output directory"
    )


def test_the_ledger_keeps_the_rows_of_validations_whose_output_is_gone(tmp_path):
    """A later `silo coverage` on other directories keeps what it does not restate (a
    validation's output need not outlive its session; docs/validation.md's ledger must)."""
    doc = tmp_path / "docs/validation.md"
    doc.parent.mkdir()
    doc.write_text("# Scorecard\n")
    _write(tmp_path / "s1/tiny/scorecard.json", _card(inverted_v=(30, 40)), 1000)
    assert main(["coverage", str(tmp_path / "s1"), "--docs", str(doc)]) == 0
    store = tmp_path / "docs/validation/coverage_ledger.json"
    first = json.loads(store.read_text())["ledger_rows"]
    # the next session: s1 is gone, a new scenario and a two-run re-check of tiny
    _write(tmp_path / "s2/tall/scorecard.json", _card("tall-silo"), 2000)
    _write(tmp_path / "s2/tiny2/scorecard.json", _card(runs=2, inverted_v=(1, 40)), 3000)
    (tmp_path / "s1/tiny/scorecard.json").unlink()
    assert main(["coverage", str(tmp_path / "s2"), "--docs", str(doc)]) == 0
    text = doc.read_text()
    assert (
        "| tiny (0.86) | perfect | inverted V | bootstrap over markers, 90% | 0.75 (30/40) |"
        in text
    )
    assert "| tall-silo (0.86) | perfect | inverted V |" in text
    rows = json.loads(store.read_text())["ledger_rows"]
    assert len(rows) == len(first) + len([r for r in first if r["scenario"] == "tiny"])
    # a re-check over as many runs replaces the stored row; --fresh forgets the store
    _write(tmp_path / "s3/tiny/scorecard.json", _card(inverted_v=(36, 40)), 4000)
    assert main(["coverage", str(tmp_path / "s3"), "--docs", str(doc)]) == 0
    assert (
        "| tiny (0.86) | perfect | inverted V | bootstrap over markers, 90% | 0.90 (36/40) |"
        in doc.read_text()
    )
    assert main(["coverage", str(tmp_path / "s3"), "--docs", str(doc), "--fresh"]) == 0
    assert "tall-silo" not in doc.read_text()


def test_a_damaged_stored_ledger_is_named_not_replaced(tmp_path, capsys):
    doc = tmp_path / "docs/validation.md"
    store = tmp_path / "docs/validation/coverage_ledger.json"
    store.parent.mkdir(parents=True)
    store.write_text('{"ledger_rows": [{"scenario": "tiny"')  # a write cut short
    _write(tmp_path / "s/tiny/scorecard.json", _card(), 1000)
    assert main(["coverage", str(tmp_path / "s"), "--docs", str(doc)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "coverage_ledger.json: expected the stored coverage ledger" in err[0]
    assert store.read_text() == '{"ledger_rows": [{"scenario": "tiny"'  # left for mending
