"""The posterior report (issue 14 item 3): its cache round-trips a chain exactly, a cached
chain is read back instead of sampled, and the section's numbers come from the posterior it is
given (a perturbed posterior changes the text), not from prose."""

import dataclasses

import numpy as np
import pytest

from analysis.models.posterior import KinematicPosterior
from analysis.report import posterior as rp
from analysis.report.tools import Report


def _fake(B0=0.0066, h=0.1, n=400, seed=0):
    rng = np.random.default_rng(seed)
    samples = np.column_stack(
        [
            B0 * (1 + 0.02 * rng.standard_normal(n)),
            0.3 + 0.05 * rng.standard_normal(n),
            h * (1 + 0.05 * rng.standard_normal(n)),
            30 + rng.standard_normal(n),
        ]
    )
    return KinematicPosterior(
        names=("B0_m", "B_growth_per_m", "top_layer_m", "discrepancy_s"),
        samples=samples,
        log_prob=-rng.random(n),
        fixed={},
        acceptance_fraction=0.4,
        autocorr_steps=np.array([12.0, 15.0, 11.0, 9.0]),
        steps=100,
        burn=20,
        walkers=5,
        timing_sd_s=0.5,
        n_recorded=499,
        n_censored=29,
        map_theta=samples[0],
    )


@pytest.fixture(scope="module")
def bdc_case():
    return [c for c in rp.thesis_cases() if c.key == "model_silo_B_of_z"]


def test_cache_round_trip_and_reuse(tmp_path, bdc_case, monkeypatch):
    p = _fake()
    path = tmp_path / "x.npz"
    rp._save(path, p)
    q = rp._load(path)
    np.testing.assert_array_equal(q.samples, p.samples)
    assert q.names == p.names and q.n_censored == 29 and q.fixed == {}
    # a cached chain is read, not sampled
    key = rp._key(bdc_case[0])
    rp._save(tmp_path / f"{key}.npz", p)
    monkeypatch.setattr(rp, "sample_kinematic_posterior", lambda *a, **k: pytest.fail("sampled"))
    got = rp.compute_posteriors(tmp_path, bdc_case)
    np.testing.assert_array_equal(got["model_silo_B_of_z"].samples, p.samples)
    # another chain setting is another cache entry
    monkeypatch.setattr(rp, "CHAIN", rp.CHAIN | {"steps": 401})
    assert rp._key(bdc_case[0]) != key


def test_the_section_reads_its_numbers_from_the_posterior(tmp_path, bdc_case, monkeypatch):
    monkeypatch.setattr(rp, "FCB_DRAWS", 12)
    texts = []
    for B0 in (0.0066, 0.0081):
        rep = Report(tmp_path / str(B0), "t")
        rp.posterior_section(rep, bdc_case, {"model_silo_B_of_z": _fake(B0)})
        texts.append("\n".join(rep.md))
        med = rep.numbers["posterior"]["model_silo_B_of_z"]["B0_m"]["median"]
        assert med == pytest.approx(B0, rel=0.01)
        assert f"{1e3 * med:.2f} [" in texts[-1]
        assert (tmp_path / str(B0) / "posterior_fcb_model_silo_B_of_z.png").exists()
    assert texts[0] != texts[1]
    # the thesis's choice (§6.3) stands beside it
    assert "6.6 / 100" in texts[0]


def test_a_frozen_posterior_is_not_edited_in_place():
    p = _fake()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.walkers = 3
