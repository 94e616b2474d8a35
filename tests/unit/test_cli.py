"""CLI arguments: bad values get a one-line error naming the option; --help explains all."""

import numpy as np
import pytest

from silo.cli import build_parser, main


@pytest.mark.parametrize(
    "argv,expect",
    [
        (["run", "--repeats", "0"], "argument --repeats: expected a whole number >= 1, got 0"),
        (["run", "--repeats", "two"], "argument --repeats: expected a whole number, got 'two'"),
        (["run", "--seed", "-3"], "argument --seed: expected a seed >= 0, got -3"),
    ],
)
def test_bad_arguments(argv, expect, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert expect in capsys.readouterr().err


def test_bad_scenario_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[scenario]\nname = "x"\n[geometry]\nwidth_mm = 300\n')
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "[geometry].width_mm" in err


def test_help_explains_every_option():
    text = build_parser()._subparsers._group_actions[0].choices["run"].format_help()
    for opt in ("--out", "--seed", "--repeats", "--quiet", "scenario"):
        assert opt in text


def test_thesis_report(tmp_path):
    """`silo thesis` writes the report, its figures and a JSON of every number in it."""
    import json

    assert main(["thesis", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "Table 3.6" in report and "Table 3.8" in report
    numbers = json.loads((tmp_path / "report.json").read_text())
    assert len(numbers["table_3_4"]) == 114 and len(numbers["fcb"]) == 5
    assert numbers["fcb"][0]["jump_rule_m"] == 0.09  # between Circles 1 and 2 (3.5.3)
    # the thesis on the regime map by the scorecard's 1 % definition, B = 6.6 / 7.03 / 8.4 mm
    # (docs/thesis_data.md), and the traced-equivalent truth it names
    np.testing.assert_allclose(
        numbers["regime_map"]["by_B"]["relative_speed@0.01"], [0.59, 0.61, 0.67], atol=0.006
    )
    assert numbers["traced_fit"]["traced_equivalent"] == "mean_speed@0.7"
    assert numbers["closure"] is None  # no --closure folders
    # every dataset's figures (Figs 3.9-3.15, 3.22-3.28, 3.35-3.41, 4.9-4.11), each linked
    for ds in ("bdc", "bde", "bdh", "pcb"):
        for kind in ("radial", "inverted_v", "zones", "cov", "fcb"):
            png = f"{ds}_{kind}.png"
            assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG" and f"({png})" in report
    for png in ("dilation.png", "discharge_rates.png", "bdc_tests.png", "bdc_front_wall.png"):
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"
    assert len(numbers["table_4_3"]) == 55 and len(numbers["table_8_1"]) == 46
    assert set(numbers["datasets"]) == {"BDC", "BDE", "BDH", "PCB"}
    # chapters 5-6: the engineering model fitted to both thesis silos, thesis's pair scored
    kin = numbers["kinematic"]
    for key in ("model_silo", "full_scale"):
        assert kin[key]["fits"]["B and h_t fitted"]["B_m"] > 0
        assert kin[key]["thesis_params_rms_s"] > 0
        for fig in (
            "model_vs_measured",
            "velocity",
            "model_fcb",
            "trajectories",
            "fcb_sensitivity",
        ):
            assert f"({key}_{fig}.png)" in report
    # chapters 7-8: both FCBs, the level-6 influx check, the stream tubes
    inv = numbers["inverse"]
    assert inv["fcb_20s"]["to the outlet"]["chosen_r0_m"] == 0.15  # the thesis's 150 mm
    # the level-6 influx check, Eqs. (8.26)-(8.27), read back (which minimum the path fits
    # find moves the values themselves: docs/inverse.md), and the prose quoting them
    from analysis.thesis.tables import thesis_facts

    ms = thesis_facts()["model_silo"]
    for mode in ("bilinear", "jump"):
        chk = inv[f"influx_{mode}"]
        assert chk["q1_m3_s"] == pytest.approx((1 - ms["dilation"]) * chk["q_influx_m3_s"])
        q_exit = ms["discharge_rate_concentric_m3_s"]
        d = (chk["q1_m3_s"] - q_exit) / q_exit
        assert chk["relative_difference"] == pytest.approx(abs(d))
        assert f"{100 * abs(d):.1f} % {'above' if d > 0 else 'below'}" in report
    for png in (
        "inverse_scan_10s",
        "inverse_fcb_20s",
        "inverse_velocity_level6",
        "inverse_fields",
        "inverse_stream_tubes",
    ):
        assert f"({png}.png)" in report


@pytest.mark.parametrize(
    "content, expect",
    [
        (None, "no scorecard.json there"),
        ("{not json", "not a scorecard"),
        ('{"scenario": "x"}', "no threshold scores"),
    ],
)
def test_a_bad_closure_folder_is_one_line_before_any_work(tmp_path, capsys, content, expect):
    d = tmp_path / "v"
    d.mkdir()
    if content is not None:
        (d / "scorecard.json").write_text(content)
    assert main(["thesis", "--out", str(tmp_path / "th"), "--closure", str(d)]) == 2
    err = capsys.readouterr().err.strip()
    assert expect in err and "\n" not in err and str(d) in err
    assert not (tmp_path / "th").exists()  # refused before the report began


def test_combined_scorecard_keeps_an_excluded_scenarios_last_one(tmp_path):
    """write_docs: a scenario's section is its scorecard with headings shifted one level and
    figures linked beside the docs; an excluded scenario with a scorecard of its own is kept
    (dated), one without is named as left out."""
    from silo.validation_docs import write_docs

    for name in ("a", "b"):
        d = tmp_path / "out" / name
        d.mkdir(parents=True)
        (d / "scorecard.md").write_text(
            f"# Validation scorecard: {name}\n\n## FCB\n\n![fig](fig.png)\n"
        )
        (d / "fig.png").write_bytes(b"\x89PNG")
    docs = tmp_path / "docs" / "validation.md"
    docs.parent.mkdir()
    write_docs(
        [tmp_path / "out" / "a" / "scorecard.md"],
        docs,
        excluded=["c"],
        kept=[tmp_path / "out" / "b" / "scorecard.md"],
    )
    text = docs.read_text()
    assert "## Validation scorecard: a" in text and "### FCB" in text
    assert "## Validation scorecard: b" in text and "Left out of the last `make validation`" in text
    assert "**c: left out of this run**" in text
    assert (
        "](validation/a/fig.png)" in text
        and (docs.parent / "validation" / "b" / "fig.png").exists()
    )


def test_headline_table_reads_the_scorecards(tmp_path):
    """The combined scorecard's headline row: a scenario's numbers from its scorecard.json."""
    import json

    from analysis.report.combined import headline_table

    st = lambda m, sd: {"mean": m, "sd": sd, "n": 2}  # noqa: E731
    fcb = {
        "jump rule": {"displacement": {"rms_d": st(8.3, 0.3), "answered": st(0.59, 0.0)}},
        "inverted V": {"displacement": {"rms_d": st(10.8, 0.4)}},
        "CoV peak": {"displacement": {"rms_d": st(19.0, 0.3)}},
    }
    agg = {
        "fcb": fcb,
        "B_fit_m": st(0.0737, 0.0056),
        "B_centre_line_m": st(0.0511, 0.0006),
        "B_truth_m": st(0.0536, 0.0048),
        "dilation_error": st(0.0001, 0.002),
        "rms_share": st(0.083, 0.006),
        "inverse_speed_rel_rms_core": st(0.13, 0.05),
        "inverse_fcb": {"displacement": {"rms_d": st(5.6, 0.4)}},
    }
    agg["fcb"]["jump rule"]["displacement"]["rms_d"] = st(None, None)  # no answer: JSON null
    (tmp_path / "scorecard.json").write_text(
        json.dumps({"scenario": "s", "aggregate": agg, "regime_number": st(0.48, 0.02)})
    )
    lines = headline_table([tmp_path / "scorecard.md"])
    assert lines[-2] == (
        "| s | 0.48 ± 0.02 | no answer | 10.8 ± 0.4 | 19.0 ± 0.3 | 5.6 ± 0.4 | "
        "73.7 ± 5.6 / 51.1 ± 0.6 / 53.6 ± 4.8 | +0.000 ± 0.002 | 8 ± 1 | "
        "0.13 ± 0.05 |"
    )


def test_regime_map_places_each_scenario_by_its_regime_number(tmp_path):
    """The regime map's rows: sorted by regime number, each method's RMS error in d / half
    widths read from the scorecard.json; the figure is written."""
    import json

    from analysis.report.combined import regime_map

    st = lambda m: {"mean": m, "sd": 0.0, "n": 2}  # noqa: E731
    for name, rn, err in (("funnel", 0.5, 4.0), ("plug", 1.0, 9.0)):
        fcb = {
            m: {"displacement": {"rms_d": st(err), "rms_half_width": st(err / 36)}}
            for m in ("jump rule", "inverted V", "CoV peak")
        }
        d = tmp_path / name
        d.mkdir()
        (d / "scorecard.json").write_text(
            json.dumps(
                {
                    "scenario": name,
                    "regime_number": st(rn),
                    "aggregate": {
                        "fcb": fcb,
                        "inverse_fcb": {"displacement": {"rms_d": st(err + 1)}},
                    },
                }
            )
        )
    lines = regime_map(
        [tmp_path / "plug" / "scorecard.md", tmp_path / "funnel" / "scorecard.md"],
        tmp_path / "map.png",
        "map.png",
    )
    rows = [ln for ln in lines if ln.startswith("| funnel") or ln.startswith("| plug")]
    assert rows == [
        "| funnel | 0.50 | 4.0 / 0.11 | 4.0 / 0.11 | 4.0 / 0.11 | 5.0 |",
        "| plug | 1.00 | 9.0 / 0.25 | 9.0 / 0.25 | 9.0 / 0.25 | 10.0 |",
    ]
    assert (tmp_path / "map.png").stat().st_size > 10_000


def test_rate_ratio_pairs_eccentric_with_concentric(tmp_path):
    import json

    from analysis.report.combined import rate_ratios

    for name, rates in (
        ("m-concentric", [1.0, 1.2]),
        ("m-eccentric", [1.65]),
        ("m-half-eccentric", [9.0]),
    ):
        (tmp_path / name).mkdir()
        (tmp_path / name / "scorecard.json").write_text(
            json.dumps({"scenario": name, "regime": [{"rate_m2_per_s": r} for r in rates]})
        )
    lines = rate_ratios(
        [tmp_path / n / "scorecard.md" for n in ("m-concentric", "m-eccentric", "m-half-eccentric")]
    )
    assert lines[0].startswith(
        "Discharge-rate ratio m-eccentric / m-concentric: 1.50 (1 and 2 runs"
    )
    assert "1.07, §3.10" in lines[0] and len(lines) == 2


def test_the_combined_scorecard_has_the_coverage_ledger_of_its_scorecards(tmp_path):
    """write_docs puts the ledger (analysis.report.coverage) of the scorecards it combines
    before the scenario sections, its figure beside the docs."""
    import json

    from analysis.report.coverage import BEGIN
    from silo.validation_docs import write_docs

    d = tmp_path / "out" / "tiny"
    d.mkdir(parents=True)
    (d / "scorecard.md").write_text("# Validation scorecard: tiny\n")
    cov = {"covered": 7, "n": 8, "interval": "bracketing rings"}
    card = {
        "scenario": "tiny",
        "measurement": {"timing_sd_s": 0.0, "lost_fraction": 0.0},
        "aggregate": {"fcb": {"jump rule": {"displacement": {"coverage": cov}}}},
        "runs": [{}],
    }
    (d / "scorecard.json").write_text(json.dumps(card))
    docs = tmp_path / "docs" / "validation.md"
    docs.parent.mkdir()
    text = write_docs([d / "scorecard.md"], docs).read_text()
    assert text.index(BEGIN) < text.index("## Validation scorecard: tiny")
    assert "| tiny (-) | perfect | jump rule | bracketing rings | 0.88 (7/8) | - | - | - |" in text
    assert (docs.parent / "validation" / "coverage_ledger.png").exists()


def _card(d, name: str, rn: float, inv_v: float) -> None:
    """A scenario's scorecard.md and .json with the fields the combined tables read."""
    import json

    st = lambda m: {"mean": m, "sd": 0.1, "n": 2}  # noqa: E731
    fcb = {m: {"displacement": {"rms_d": st(inv_v)}} for m in ("jump rule", "CoV peak")}
    fcb["inverted V"] = {"displacement": {"rms_d": st(inv_v), "rms_half_width": st(0.5)}}
    d.mkdir(parents=True, exist_ok=True)
    card = {"scenario": name, "aggregate": {"fcb": fcb}, "regime_number": st(rn), "runs": []}
    (d / "scorecard.json").write_text(json.dumps(card))
    (d / "scorecard.md").write_text(
        f"# Validation scorecard: {name}\n\ninverted V {inv_v}\n\n![fig](fig.png)\n"
    )
    (d / "fig.png").write_bytes(b"\x89PNG")


def test_one_scenarios_validation_replaces_its_part_of_the_combined_scorecard(tmp_path):
    """update_docs (silo validate NAME --docs FILE): the scenario's section, headline row and
    regime-map row are replaced, a new scenario's added (its regime row in regime-number
    order, its section before the kept ones), every other line is unchanged, and the regime
    map's figure is drawn from the table."""
    from silo.validation_docs import update_docs, write_docs

    out, docs = tmp_path / "out", tmp_path / "docs" / "validation.md"
    docs.parent.mkdir()
    _card(out / "a", "a", 0.5, 10.0)
    _card(out / "b", "b", 0.9, 20.0)
    _card(out / "k", "k", 0.7, 30.0)
    write_docs(
        [out / "a" / "scorecard.md", out / "b" / "scorecard.md"],
        docs,
        kept=[out / "k" / "scorecard.md"],
    )
    before = docs.read_text().splitlines()
    (docs.parent / "validation" / "regime_map.png").unlink()
    _card(out / "a", "a", 0.5, 11.0)  # re-validated
    _card(out / "c", "c", 0.6, 40.0)  # new
    update_docs(out / "a" / "scorecard.md", docs)
    text = update_docs(out / "c" / "scorecard.md", docs).read_text()
    lines = text.splitlines()
    assert "inverted V 11.0" in text and "inverted V 10.0" not in text
    assert text.index("inverted V 40.0") < text.index("Left out of the last")
    table = lines[lines.index("## Regime map") :]
    table = table[table.index("|---|---|---|---|---|---|") + 1 :]
    regime = [x.split("|")[1].strip() for x in table[: table.index("")]]
    assert regime == ["a", "c", "k", "b"]  # regime numbers 0.5, 0.6, 0.7, 0.9
    headline = [x for x in lines if x.startswith("| a | 0.50 ± 0.10")]
    assert len(headline) == 1 and "11.0 ± 0.1" in headline[0]
    assert [x for x in lines if x.startswith("| c | 0.60 ± 0.10")]  # c's headline row added
    assert set(before) ^ set(lines) == {
        *[x for x in before + lines if x.startswith(("| a |", "| c |"))],
        "inverted V 10.0",
        "inverted V 11.0",
        "## Validation scorecard: c",
        "inverted V 40.0",
        "![fig](validation/c/fig.png)",
    }
    assert (docs.parent / "validation" / "regime_map.png").exists()
    assert (docs.parent / "validation" / "c" / "fig.png").exists()
    # a section whose heading was marked by hand is still that scenario's, and a kept one
    docs.write_text(
        text.replace(
            "## Validation scorecard: k", "## Validation scorecard: k (kept, 2026-12-13)"
        ).replace("*Left out of the last", "*Left out")
    )
    _card(out / "d", "d", 0.8, 50.0)
    text = update_docs(out / "d" / "scorecard.md", docs).read_text()
    assert text.index("inverted V 50.0") < text.index("## Validation scorecard: k (kept")
    text = update_docs(out / "k" / "scorecard.md", docs).read_text()  # k re-validated
    assert text.count("## Validation scorecard: k") == 1 and "(kept" not in text


def test_check_docs_says_whether_the_combined_scorecard_still_holds(tmp_path):
    """check_docs (silo validate NAME --docs FILE --check): nothing after the update it
    checks against, the changed score line (-/+) when the scenario's scores moved, the timing
    line never, a scenario not yet in the file as added lines; the file and its figures are
    left untouched."""
    from silo.validation_docs import check_docs, update_docs, write_docs

    out, docs = tmp_path / "out", tmp_path / "docs" / "validation.md"
    docs.parent.mkdir()
    md = out / "a" / "scorecard.md"

    def timed(wall: str) -> None:
        md.write_text(md.read_text().replace("inverted V", f"Wall time {wall} s\ninverted V"))

    _card(out / "a", "a", 0.5, 10.0)
    timed("94")
    _card(out / "b", "b", 0.9, 20.0)
    write_docs([md, out / "b" / "scorecard.md"], docs)
    assert check_docs(md, docs) == []
    _card(out / "a", "a", 0.5, 10.0)
    timed("12")
    assert check_docs(md, docs) == []  # another wall time is the machine's, not a score
    _card(out / "a", "a", 0.5, 11.0)
    timed("12")
    before = docs.read_bytes()
    figs = sorted(p.name for p in (docs.parent / "validation").rglob("*"))
    diff = check_docs(out / "a" / "scorecard.md", docs)
    changed = [x for x in diff[2:] if x[:1] in "+-"]
    assert "-inverted V 10.0" in changed and "+inverted V 11.0" in changed
    assert {x[1:4] for x in changed} == {"inv", "| a"}  # the score and the headline row
    assert docs.read_bytes() == before
    assert sorted(p.name for p in (docs.parent / "validation").rglob("*")) == figs
    _card(out / "c", "c", 0.6, 40.0)
    added = [x for x in check_docs(out / "c" / "scorecard.md", docs)[2:] if x[:1] in "+-"]
    assert "+## Validation scorecard: c" in added and all(x[0] == "+" for x in added)
    update_docs(out / "a" / "scorecard.md", docs)
    assert check_docs(out / "a" / "scorecard.md", docs) == []


def test_validate_check_needs_one_scenario_and_docs(tmp_path, capsys):
    """silo validate --check without --docs FILE (or with --all) is refused in one line
    before any run starts."""
    from silo.cli import main

    for extra in ([], ["--all", "--docs", str(tmp_path / "v.md")]):
        rc = main(["validate", "tiny", "--out", str(tmp_path / "o"), "--check", *extra])
        assert rc == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--check" in err[0] and "--docs FILE" in err[0]
    assert not (tmp_path / "o").exists()


def test_a_task_refuses_to_run_on_code_changed_since_its_worker_loaded_it(tmp_path, monkeypatch):
    """simulate, score and regime_of (the validation's worker tasks) check the project's
    files against the ones their process loaded (same_code) before anything else: on a
    change they raise CodeChangedError and touch nothing, so a scorecard cannot mix two
    versions of the code; unchanged, the check passes."""
    import pytest

    from silo import validation_runs as vr
    from silo_io.scenario_toml import builtin_text

    vr.same_code()  # nothing changed since this test process loaded the code
    monkeypatch.setattr(vr, "_source_hash", lambda: "0123456789abcdef")
    run = tmp_path / "run"
    for call in (
        lambda: vr.simulate(builtin_text("tiny"), 1, str(run)),
        lambda: vr.score(str(run), vr.MeasurementModel(), 1),
        lambda: vr.regime_of(str(run)),
    ):
        with pytest.raises(vr.CodeChangedError, match="files changed while this ran"):
            call()
    assert not run.exists()


def test_code_changed_during_a_validation_is_one_line(tmp_path, capsys, monkeypatch):
    """silo validate: a CodeChangedError from a worker is one line on stderr, exit 2."""
    import silo.validation
    from silo.cli import main
    from silo.validation_runs import CodeChangedError

    def changed(*args, **kw):
        raise CodeChangedError("the project's files changed while this ran (loaded a, now b)")

    monkeypatch.setattr(silo.validation, "validate", changed)
    assert main(["validate", "tiny", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "files changed while this ran" in err[0]


def test_validate_docs_of_one_scenario_needs_an_existing_file(tmp_path, capsys):
    """silo validate NAME --docs FILE refuses a FILE that is not there before any run starts
    (one line naming it), since one scenario cannot make the combined scorecard."""
    from silo.cli import main

    missing = tmp_path / "nope.md"
    rc = main(
        ["validate", "tiny", "--repeats", "1", "--out", str(tmp_path / "o"), "--docs", str(missing)]
    )
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(missing) in err[0] and "no combined scorecard" in err[0]
    assert not (tmp_path / "o").exists()
