"""Finite-difference Jacobians of least-squares fits in one vectorised call (issue 14 item 6).

``scipy.optimize.least_squares`` differentiates a residual numerically by calling it once per
parameter, with that parameter stepped. A fit with many parameters (the stream-tube fan: one
per streamline and level; a path: one per node) spends most of its time there, in Python
overhead, not arithmetic. The ``workers`` argument of ``least_squares`` maps those calls;
:class:`BatchedSteps` is a map that stacks the stepped parameter vectors and hands them to a
residual written for a leading batch axis, so a Jacobian of ``n`` columns costs one
vectorised evaluation instead of ``n``.

The steps, differences and quotients stay scipy's own, so the Jacobian is the one scipy would
compute whenever each row of the batched evaluation equals the single evaluation bit for bit.
Each residual that uses it is tested for that (``tests/unit/analysis/core/test_batched.py``), and the scorecards
it enters were compared field for field before and after: a fit that depends on the last bits
of its input (the fan, ``docs/uncertainty.md``) must not move because its Jacobian got faster.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np


class BatchedSteps:
    """A map-like callable for ``least_squares(..., workers=BatchedSteps(batch_fun))``.

    Parameters
    ----------
    batch_fun : the residual for a batch of parameter vectors, ``(P, n) -> (P, m)``, each row
        equal to the residual of that row alone
    """

    def __init__(self, batch_fun: Callable[[np.ndarray], np.ndarray]):
        self.batch_fun = batch_fun

    def __call__(self, fun: Callable, xs: Iterable) -> list[np.ndarray]:
        """The residuals at the stepped points ``xs``; ``fun`` (scipy's wrapper of the
        residual, one point at a time) is not called."""
        X = np.array(list(xs), float)
        if len(X) == 0:
            return []
        return list(np.asarray(self.batch_fun(X), float))
