"""The thesis report's self-checks, full-scale and dilation/discharge-rate sections: computed
on the thesis's data (numbers against the thesis's tables and text), then rendered from the
result alone (issue 13 item 4: a perturbed result changes the text)."""

import dataclasses

import pytest

from analysis.report.checks import compute_checks, render_checks
from analysis.report.dilation_rates import compute_dilation_and_rates, render_dilation_and_rates
from analysis.report.full_scale import compute_full_scale, render_full_scale
from analysis.report.tools import Report
from analysis.thesis.loaders import load_table_3_3


def _text(render, result, tmp_path) -> str:
    rep = Report(tmp_path, "t")
    render(rep, result)
    return "\n".join(rep.md)


def test_checks_cover_every_printed_cell_and_render_their_count(tmp_path):
    c = compute_checks(load_table_3_3())
    # Table 3.4: 114 cells, Table 4.3: 55, Table 8.1: 46 (the tables as printed)
    assert (len(c.table_3_4), len(c.table_4_3), len(c.table_8_1)) == (114, 55, 46)
    ok = sum(r.ok for r in c.table_8_1)
    text = _text(render_checks, c, tmp_path)
    assert f"**Table 8.1 from Table 3.3:** {ok} of 46 cells within 2 %." in text
    # one more cell off: the count and the table of differing cells follow the result
    first_ok = next(i for i, r in enumerate(c.table_8_1) if r.ok)
    worse = list(c.table_8_1)
    worse[first_ok] = dataclasses.replace(worse[first_ok], ok=False, diff_pct=87.6)
    moved = _text(render_checks, dataclasses.replace(c, table_8_1=worse), tmp_path)
    assert f"**Table 8.1 from Table 3.3:** {ok - 1} of 46 cells within 2 %." in moved
    assert "+87.6 %" in moved and "+87.6 %" not in text


def test_full_scale_reproduces_the_thesis_reading_and_renders_it(tmp_path):
    s = compute_full_scale()
    # 161 detected markers (Table 4.2, §4.4); the largest adjacent-ring jumps at Levels 1-3
    # (§4.5.2.3: 3.28, 2.22, 1.93 hr) from Table 4.2's times, within 0.05 hr
    assert len(s.table) == 161
    for j, hr in zip(s.jumps, (3.28, 2.22, 1.93)):
        assert j.thesis_s == pytest.approx(hr * 3600)
        assert j.ours_s / 3600 == pytest.approx(hr, abs=0.05)
    assert len(s.cov_peaks_m) == 7
    text = _text(render_full_scale, s, tmp_path)
    assert "(thesis: r = 0.921 m at levels 4-6, no clear peak at 7)" in text
    moved = dataclasses.replace(s, thesis_cov_peak_m=1.0, jumps=s.jumps[:1])
    moved_text = _text(render_full_scale, moved, tmp_path)
    assert "(thesis: r = 1.000 m at levels 4-6" in moved_text
    assert "the thesis reads levels 1-1 only" in moved_text


def test_dilation_and_rates_reproduce_table_3_8_and_render_them(tmp_path):
    c = compute_dilation_and_rates()
    # Eq. (3.11) on Table 3.8's own volumes gives its printed dilations to 0.15 point (the
    # 30 s row, read with its stray digit corrected, gives 18.6 against the printed 18.5:
    # docs/thesis_data.md, Table 3.8)
    for r in c.dilation:
        assert r.ours_pct == pytest.approx(r.thesis_pct, abs=0.15)
    # §3.9: 554.7 kg/m^3 at rest dilated by the mean 17.7 % is 456.5 kg/m^3 (0.2 %)
    assert c.flowing_density_kg_m3 == pytest.approx(456.5, rel=2e-3)
    assert len(c.rates) == 6 and c.measured_m3_s == 4.97e-4
    text = _text(render_dilation_and_rates, c, tmp_path)
    assert f"{c.flowing_density_kg_m3:.1f} kg/m^3 (thesis 456.5)" in text
    assert "predicted against the measured 4.97e-4 m^3/s" in text
    moved = dataclasses.replace(c, flowing_density_kg_m3=400.0, measured_m3_s=5.0e-4)
    moved_text = _text(render_dilation_and_rates, moved, tmp_path)
    assert "400.0 kg/m^3 (thesis 456.5)" in moved_text
    assert "predicted against the measured 5.00e-4 m^3/s" in moved_text
