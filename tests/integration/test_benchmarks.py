"""The benchmark scripts run end to end on small inputs: a script whose API drifted from the
library's fails here instead of at ``make beverloo`` or ``make bench`` (bench_beverloo read the
calibration's run point, and bench_dem the run summary, as dicts after they became the typed
``Regime`` and ``RunSummary``, and nothing noticed)."""

import importlib.util
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_beverloo_benchmark_measures_a_rate_that_grows_with_the_outlet(tmp_path):
    bench = _script("bench_beverloo")
    out, md = tmp_path / "bev", tmp_path / "docs" / "beverloo.md"
    argv = ["tiny", "--widths-d", "6,8,10,12", "--seeds", "1", "--fill-m", "0.15"]
    assert bench.main(argv + ["--time-limit-s", "2", "--out", str(out), "--md", str(md)]) == 0
    res = json.loads((out / "beverloo.json").read_text())
    rates = np.array(res["rates_m2_per_s"])
    # Beverloo: the rate rises with the outlet width, W ~ (D - k d)^n with n > 0
    assert np.all(np.isfinite(rates)) and not any(res["jammed"])
    assert np.all(np.diff(rates) > 0), rates
    assert 0.5 <= res["free"]["n"] <= 3.0  # inside the fit's bounds, not stuck on one
    assert (md.parent / "validation" / "beverloo.png").stat().st_size > 0


def test_dem_benchmark_times_a_small_silo(tmp_path, capsys):
    bench = _script("bench_dem")
    md = tmp_path / "dem.md"
    assert (
        bench.main(["--sizes", "500", "--discharge-s", "0.5", "--skip-default", "--out", str(md)])
        == 0
    )
    row = next(line for line in md.read_text().splitlines() if line.startswith("| 5"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    n, steps, share = int(cells[0]), int(cells[1]), float(cells[3])
    assert 450 <= n <= 650  # sized for about 500 particles
    assert steps > 500 and 0 < share <= 100  # the fill and 0.5 s of discharge at 1 ms


def test_compaction_benchmark_settles_a_column_below_the_plane_s_packing():
    row = _script("bench_compaction").settle(10, 0.018)  # coarse hexagons: a few hundred
    # rigid polygons cannot fill more than the plane; a settled bed is well above loose
    assert 0.7 < row["packing_fraction"] <= 1.0, row
    assert 0.7 < row["fill_height_m"] < 1.0, row  # the model silo's 0.87 m fill, roughly


def test_fan_jitter_refits_the_fan_on_perturbed_copies_of_the_times(tiny_run):
    """benchmarks/fan_jitter.py: its unperturbed row is the scorecard's own fan and early FCB
    (the same functions on the same experiment, so equal to the last digit), and a copy of the
    times moved by one part in 10^15 is fitted too."""
    from analysis.validation.scorecard import score_inverse
    from analysis.validation.synthetic import MeasurementModel
    from silo.validation import build_table
    from silo_io.run_log import read_run

    out, status = tiny_run
    assert status == 0
    rows = _script("fan_jitter").jitter(out, eps=(1e-15,), seed=1)
    assert [r[0] for r in rows] == [0.0, 1e-15]
    inv = score_inverse(build_table(str(out), MeasurementModel(), 1), read_run(out / "run.mcap"))
    edge = inv.fcb["displacement"]
    assert rows[0][1] == inv.cost and rows[0][3:5] == (edge.rms_d, edge.interval_width_d)
    assert all(np.isfinite(r[1]) and r[1] > 0 for r in rows)


def test_fan_interval_widths_are_the_scorecards_intervals(tiny_run):
    """benchmarks/fan_interval_widths.py refits the fan as the scorecard does
    (scorecard.fan_fit): the mean of its widths where a truth exists is the scorecard's mean
    interval width (in particle diameters, to 1e-12), and its 2 cost is the fan's."""
    from analysis.validation.fcb_scores import particle_diameter
    from analysis.validation.scorecard import score_inverse
    from analysis.validation.synthetic import MeasurementModel
    from silo.validation import build_table
    from silo_io.run_log import read_run

    out, status = tiny_run
    assert status == 0
    rows = _script("fan_interval_widths").widths(out, MeasurementModel())
    log = read_run(out / "run.mcap")
    inv = score_inverse(build_table(str(out), MeasurementModel(), log.seed), log)
    edge = inv.fcb["displacement"]
    scored = [width for _, _, _, width, truth, _, _ in rows if np.isfinite(truth)]
    assert len(scored) == edge.covered_n
    d = particle_diameter(log)
    np.testing.assert_allclose(np.mean(scored) / d, edge.interval_width_d, rtol=1e-12)
    assert rows[0][6] == 2 * inv.cost


def test_fan_starts_refits_the_scorecards_fan_from_each_start(tiny_run):
    """benchmarks/fan_starts.py: from factor 1 it is the scorecard's fan (the same cost and
    edge RMS, to the last digit); its starting cost is the start's own (a fit of one
    evaluation takes no step); and no start ends above where it began (least squares accepts
    only steps that lower the cost)."""
    from analysis.validation.scorecard import fan_fit, score_inverse
    from analysis.validation.synthetic import MeasurementModel
    from silo.validation import build_table
    from silo_io.run_log import read_run

    out, status = tiny_run
    assert status == 0
    script = _script("fan_starts")
    rows = script.starts(out, factors=(1.0, 0.3))
    log = read_run(out / "run.mcap")
    table = build_table(str(out), MeasurementModel(), log.seed)
    inv = score_inverse(table, log)
    assert rows[0][2] == inv.cost and rows[0][5] == inv.fcb["displacement"].rms_d
    assert fan_fit(table, log, starts=(1.0,), max_nfev=1).result.nfev == 1
    assert all(r[2] <= r[1] for r in rows)
    scan, best, rms_best, rms_centre = script.summary(rows)
    assert rms_centre == rows[0][5]
    assert best == min((r for r in rows if r[3]), key=lambda r: r[2])[0]
    costs = [(1.0, 9.0, c) for c in (1.0, 1.0005, 2.0)]  # (factor, start, end): 2 ends
    assert script.distinct_ends(costs) == 2


def test_fan_shapes_scores_the_scorecards_fan_and_a_shaped_one(tiny_run):
    """benchmarks/fan_shapes.py: its free fan is the scorecard's (the same cost and edge RMS,
    to the last digit); a shaped fan of degree 1 is another fit (another cost); and its table
    pools the interval's coverage over the runs' level-sides."""
    from analysis.validation.scorecard import score_inverse
    from analysis.validation.synthetic import MeasurementModel
    from silo.validation import build_table
    from silo_io.run_log import read_run

    out, status = tiny_run
    assert status == 0
    script = _script("fan_shapes")
    rows = script.shapes(out, degrees=(1,))
    log = read_run(out / "run.mcap")
    inv = score_inverse(build_table(str(out), MeasurementModel(), log.seed), log)
    (free, free_score, _), (one, shaped, _) = rows
    assert free is None and one == 1
    assert free_score.cost == inv.cost
    assert free_score.fcb["displacement"].rms_d == inv.fcb["displacement"].rms_d
    assert shaped.error is None and shaped.cost != inv.cost
    assert script.scenario_of(Path("tiny-45702412e5-seed12")) == "tiny"
    line = script.table_rows({"tiny": {None: [(free_score, 0.1)] * 2}})[0]
    e = free_score.fcb["displacement"]
    assert f"({2 * e.covered}/{2 * e.covered_n})" in line
