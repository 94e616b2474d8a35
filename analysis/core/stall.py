"""Stopping a least-squares fit that crawls along a flat valley (issue 14 items 1 and 6).

``scipy.optimize.least_squares`` stops when one step lowers the cost by less than ``ftol`` of
it. A fit whose objective has a nearly flat valley (the stream-tube fan on a noisy record:
outer tubes the data barely constrain) can take thousands of steps that each lower the cost
by slightly more than that, moving nothing a researcher reads. On model-silo-shallow's seed
1 the fan's cost fell from 1.289183 to 1.289146 (3e-5 of it) between iteration 84 and the
end of its evaluation budget (2000), while no edge moved by 0.01 particle diameters: 6.5 s
of fitting, 0.3 s when stopped at the stall (``docs/uncertainty.md``).

:class:`StallStop` is a ``least_squares`` callback that ends such a fit when the cost has
fallen by less than ``rtol`` of it over the last ``window`` iterations; the result then has
``status`` :data:`STALLED` (scipy's code for a callback's stop) and ``success`` False, as a
fit that ran out of evaluations has: it did not meet its tolerances, and says so.
"""

from __future__ import annotations

from collections import deque

#: ``OptimizeResult.status`` of a fit a callback stopped (scipy's code), here a stall
STALLED = -2


class StallStop:
    """A ``least_squares(..., callback=StallStop())`` that stops a crawling fit.

    Parameters
    ----------
    window : iterations over which the cost must fall by at least ``rtol`` of itself
    rtol : that relative fall [-]

    Attributes
    ----------
    message : the reason, for the result's ``message`` once it stopped the fit
    """

    def __init__(self, window: int = 20, rtol: float = 1e-6):
        if window < 1 or not rtol > 0:
            raise ValueError(f"window >= 1 and rtol > 0 expected, got {window}, {rtol}")
        self.window, self.rtol = int(window), float(rtol)
        self._costs: deque = deque(maxlen=self.window + 1)
        self.message = (
            f"stalled: the cost fell by less than {self.rtol:g} of itself over "
            f"{self.window} iterations"
        )

    def __call__(self, intermediate_result) -> None:
        """Record an iteration's cost; raise StopIteration once the fit has stalled (scipy
        passes the iterate as ``intermediate_result``, by this parameter's name)."""
        self._costs.append(float(intermediate_result.cost))
        if len(self._costs) > self.window:
            then, now = self._costs[0], self._costs[-1]
            if then - now <= self.rtol * abs(now):
                raise StopIteration
