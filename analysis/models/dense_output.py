"""An RK45 solution's dense output with its segments stacked in arrays
(:class:`StackedDense`): the engineering model's top-layer root search evaluates one state at
each of many points per iteration (:mod:`analysis.models.engineering_model`, issue 14 item 6).
"""

from __future__ import annotations

import numpy as np


class StackedDense:
    """An RK45 solution's dense output (``scipy.integrate.OdeSolution`` of ``RkDenseOutput``
    segments) with its segments stacked in arrays, so that one state at each of many points
    (a root search over every caught path at once asks for that ~7 times a prediction) is one
    vectorised evaluation, not a Python loop over the segments with every state computed.
    The segment choice and the polynomial are scipy's (``OdeSolution.__call__``,
    ``RkDenseOutput._call_impl``); only the summation order differs (last-bit). It reads
    attributes scipy does not document (``interpolants``, ``ts_sorted``, ``side``; ``Q``,
    ``y_old``, ``t_old``, ``h`` of each segment, as in scipy 1.15-1.17): the unit test against
    ``OdeSolution`` itself fails if a release changes them."""

    def __init__(self, ode_solution):
        parts = ode_solution.interpolants
        self.ts_sorted, self.side = ode_solution.ts_sorted, ode_solution.side
        self.ascending, self.n = ode_solution.ascending, len(parts)
        self.t_old = np.array([p.t_old for p in parts])
        self.h = np.array([p.h for p in parts])
        self.y_old = np.stack([p.y_old for p in parts])  # (segments, states)
        self.Q = np.stack([p.Q for p in parts])  # (segments, states, order + 1)

    def _segments(self, x: np.ndarray) -> np.ndarray:
        # np.clip's, without its wrapper (a root search asks ~7 times a prediction)
        seg = np.minimum(
            np.maximum(np.searchsorted(self.ts_sorted, x, side=self.side) - 1, 0), self.n - 1
        )
        return seg if self.ascending else self.n - 1 - seg

    def _powers(self, x: np.ndarray, seg: np.ndarray) -> np.ndarray:
        xn = (x - self.t_old[seg]) / self.h[seg]
        return np.cumprod(np.repeat(xn[:, None], self.Q.shape[2], axis=1), axis=1)

    def at(self, x, rows) -> np.ndarray:
        """One state of each point: state ``rows[j]`` at ``x[j]``.

        Parameters
        ----------
        x : (m,) values of the solver's independent variable (arrays broadcast)
        rows : (m,) state indices

        Returns
        -------
        numpy.ndarray
            (m,) the states' values
        """
        x, rows = np.asarray(x, float), np.asarray(rows)
        if x.shape != rows.shape:
            x, rows = np.broadcast_arrays(x, rows)
        seg = self._segments(x)
        p = self._powers(x, seg)
        return self.h[seg] * np.einsum("mk,mk->m", self.Q[seg, rows], p) + self.y_old[seg, rows]

    def __call__(self, x) -> np.ndarray:
        """Every state at each point, as ``OdeSolution.__call__``.

        Parameters
        ----------
        x : (m,) values of the solver's independent variable

        Returns
        -------
        numpy.ndarray
            (states, m)
        """
        x = np.asarray(x, float)
        seg = self._segments(x)
        p = self._powers(x, seg)
        y = self.h[seg][:, None] * np.einsum("msk,mk->ms", self.Q[seg], p) + self.y_old[seg]
        return y.T
