"""The stall stop of least-squares fits (analysis.core.stall): it ends a crawl, never a fit on
its way down, and a fan it stops is kept as a result that did not converge."""

import numpy as np
import pytest
from scipy.optimize import OptimizeResult

from analysis.core.stall import STALLED, StallStop
from analysis.inverse import stream_tubes


def _feed(stop: StallStop, costs) -> int | None:
    """The iteration at which ``stop`` raises on this cost history (None: never)."""
    for i, c in enumerate(costs):
        try:
            stop(OptimizeResult(cost=c))
        except StopIteration:
            return i
    return None


def test_a_crawl_stops_after_its_window():
    # 1e-8 of the cost an iteration, as model-silo-shallow's fan crawls (seed 1): 20
    # iterations lower it by 2e-7 < 1e-6, so the stop comes at the 21st cost recorded
    crawl = 1.2891831 * (1 - 1e-8) ** np.arange(2000)
    assert _feed(StallStop(20, 1e-6), crawl) == 20


def test_a_slow_descent_is_not_a_stall():
    # slower than the slowest stretch seen before a fan's fall (7.78 to 7.74 over 30
    # iterations, 2e-4 of the cost an iteration), and a geometric convergence to a floor of
    # 1.0 that still gains 1e-5 of the cost every 20 iterations
    slow = 7.784961 * (1 - 1.7e-4) ** np.arange(500)
    assert _feed(StallStop(20, 1e-6), slow) is None
    to_floor = 1.0 + 1e-3 * 0.9 ** (np.arange(60) / 2)
    assert _feed(StallStop(20, 1e-6), to_floor) is None


def test_a_cost_that_rises_or_stands_counts_as_stalled():
    assert _feed(StallStop(3, 1e-6), [1.0, 1.0, 1.0, 1.0, 1.0]) == 3
    assert _feed(StallStop(3, 1e-6), [1.0, 0.9, 0.95, 1.1]) == 3


@pytest.mark.parametrize("window, rtol", [(0, 1e-6), (20, 0.0), (20, float("nan"))])
def test_bad_settings_are_named(window, rtol):
    with pytest.raises(ValueError, match="window >= 1 and rtol > 0"):
        StallStop(window, rtol)


def _circle(x):
    """Residuals with a circular valley: the cost falls slowly along the angle."""
    x = np.asarray(x, float)
    radius = np.hypot(x[..., 0], x[..., 1])
    angle = np.arctan2(x[..., 1], x[..., 0])
    return np.stack([100 * (radius - 1), 1 - 1e-6 * angle], axis=-1)


def test_the_fan_keeps_a_stalled_fit_as_not_converged(monkeypatch):
    # a stall rule so strict that the second iteration ends the fit: the result is kept,
    # with scipy's callback status, success False and the stall's reason
    monkeypatch.setattr(stream_tubes, "STALL", (1, 1.0))
    res, costs = stream_tubes._lowest_cost(_circle, {1.0: np.array([1.0, 0.0])}, 3000)
    assert res.status == STALLED and not res.success
    assert res.message.startswith("stalled: the cost fell by less than 1")
    assert costs[1.0] == pytest.approx(res.cost)
    # the default rule leaves this fit, which meets ftol in about 20 evaluations, alone
    monkeypatch.undo()
    res, _ = stream_tubes._lowest_cost(_circle, {1.0: np.array([1.0, 0.0])}, 3000)
    assert res.success and res.status > 0
