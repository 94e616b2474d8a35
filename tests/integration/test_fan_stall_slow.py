"""The stream-tube fan's stall stop on the run where it matters (about 4 minutes: the default
scenario's seed 1 simulated; marked slow, `make test-slow`).

On that run the fan, left to its budget, crawls for 2000 evaluations along a flat valley
(``analysis.core.stall``). The stall stop must end it long before, and where it ends must be
where the crawl would have: the same edges (within 0.05 particle diameters at every level) and
the same cost (within 1e-4 of it). Measured on this machine: 126 evaluations, the edges equal
to 0.01 d, the costs 1.289183 and 1.289146.
"""

import numpy as np
import pytest

from analysis.core.stall import STALLED
from analysis.inverse import stream_tubes
from analysis.validation import scorecard
from analysis.validation.synthetic import MeasurementModel
from silo.validation_runs import build_table, simulate
from silo_io.run_log import read_run
from silo_io.scenario_toml import builtin_text, load_scenario


def _fan(table, log, diameter_m, monkeypatch):
    """The fan the scorecard fits (:func:`analysis.validation.scorecard.score_inverse`, its own
    set-up), caught on its way out, and its edges [d]."""
    fits = []

    def keep(*args, **kw):
        fits.append(stream_tubes.fit_stream_tubes(*args, **kw))
        return fits[-1]

    monkeypatch.setattr(scorecard, "fit_stream_tubes", keep)
    scorecard.score_inverse(table, log)
    (fan,) = fits
    return fan, np.concatenate(list(fan.fcb_m.values())) / diameter_m


@pytest.mark.slow
def test_the_fan_stops_its_crawl_where_the_crawl_would_end(tmp_path, monkeypatch):
    s = load_scenario("model-silo-shallow")  # the run the stall stop was measured on
    run_dir = tmp_path / "run"
    simulate(builtin_text(s.name), 1, str(run_dir))
    table = build_table(str(run_dir), MeasurementModel(), 1)
    log = read_run(run_dir / "run.mcap", particles="first", fields=True)
    d = s.material.diameter_m
    stopped, edges = _fan(table, log, d, monkeypatch)
    monkeypatch.setattr(stream_tubes, "STALL", (10**6, 1e-300))  # no stall stop
    crawled, edges_crawled = _fan(table, log, d, monkeypatch)
    assert crawled.result.status == 0 and crawled.result.nfev >= 2000  # the crawl is there
    assert stopped.result.status == STALLED and stopped.result.nfev < 300
    assert not stopped.converged
    np.testing.assert_allclose(edges, edges_crawled, atol=0.05)
    assert stopped.result.cost == pytest.approx(crawled.result.cost, rel=1e-4)
