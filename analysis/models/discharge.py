"""The discharge of a silo: discharged volume against time, for a constant rate, a rate
function, or a measured record smoothed (Zhang 1997, Eq. (6.4)). The engineering model maps
its paths' discharged volumes to times through it (:mod:`analysis.models.engineering_model`),
and the inverse analysis its moving times Eq. (7.21)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.interpolate import BPoly
from scipy.optimize import nnls
from scipy.special import comb


@dataclass(frozen=True)
class Discharge:
    """Discharged volume against time, for a constant rate or a rate function.

    ``rate`` [m^3/s; planar m^2/s per unit depth] is a number or a callable of t [s];
    ``t_end_s`` the end of discharge [s]."""

    rate: float | Callable
    t_end_s: float

    @functools.cached_property  # built once: fits ask for volumes thousands of times
    def _grid(self):
        t = np.linspace(0.0, self.t_end_s, 4001)
        q = (
            np.asarray(self.rate(t), float)
            if callable(self.rate)
            else np.full_like(t, float(self.rate))
        )
        if np.any(q < 0):
            raise ValueError("rate: expected a discharge rate >= 0 at every time")
        return t, cumulative_trapezoid(q, t, initial=0.0)

    @property
    def volume_end(self) -> float:
        """Volume discharged by ``t_end_s``."""
        if not callable(self.rate):
            return float(self.rate) * self.t_end_s
        return float(self._grid[1][-1])

    def time_of(self, volume) -> np.ndarray:
        """The time at which a volume had left.

        Parameters
        ----------
        volume : discharged volume(s) [m^3; planar m^2 per unit depth]

        Returns
        -------
        numpy.ndarray
            [s]; ``inf`` beyond the end of discharge
        """
        v = np.asarray(volume, float)
        if not callable(self.rate):
            t = v / float(self.rate)
        else:
            tg, vg = self._grid
            t = np.interp(v, vg, tg)
        return np.where(v > self.volume_end * (1 + 1e-12), np.inf, t)

    def volume_at(self, t_s) -> np.ndarray:
        """The volume discharged by a time.

        Parameters
        ----------
        t_s : time(s) since opening [s]

        Returns
        -------
        numpy.ndarray
            [m^3; planar m^2 per unit depth]
        """
        if not callable(self.rate):
            return float(self.rate) * np.asarray(t_s, float)
        tg, vg = self._grid
        return np.interp(t_s, tg, vg)

    def rate_at(self, t_s) -> np.ndarray:
        """The discharge rate at a time.

        Parameters
        ----------
        t_s : time(s) since opening [s]

        Returns
        -------
        numpy.ndarray
            [m^3/s; planar m^2/s per unit depth]; 0 after the end
        """
        return (
            np.asarray(self.rate(t_s), float)
            if callable(self.rate)
            else np.full(np.shape(t_s), float(self.rate))
        )

    @classmethod
    def from_record(cls, t_s, volume_m3, t_end_s: float, degree: int = 4) -> Discharge:
        """The discharge from a measured record of discharged volume against time.

        The record (a load cell's, or the simulator's) is a staircase of single exits, so it is
        smoothed, not interpolated: ``V(t)`` is fitted by least squares with a polynomial of
        ``degree`` (default 4: the rate is a cubic in ``t``, the form of the thesis's Eq. (6.4)) in
        Bernstein form on ``[0, t_end_s]`` with ``V(0) = 0`` and non-decreasing coefficients
        (``scipy.optimize.nnls`` on their increments), so the rate is >= 0 everywhere by
        construction. Samples after ``t_end_s`` are ignored.

        Parameters
        ----------
        t_s : (n,) times since opening [s]
        volume_m3 : (n,) bulk volume discharged by then [m^3; planar m^2 per metre]
        t_end_s : end of discharge [s]
        degree : the polynomial's degree

        Returns
        -------
        Discharge
            its rate the smoothed record's derivative
        """
        t = np.asarray(t_s, float)
        v = np.asarray(volume_m3, float)
        keep = (t >= 0) & (t <= t_end_s * (1 + 1e-12)) & np.isfinite(v)
        t, v = t[keep], v[keep]
        if len(t) < degree or t_end_s <= 0:
            raise ValueError(
                f"discharge record: expected at least {degree} samples in "
                f"[0, {t_end_s}] s, got {len(t)}"
            )
        x = t / t_end_s
        k = np.arange(degree + 1)
        bern = comb(degree, k)[None, :] * x[:, None] ** k * (1 - x[:, None]) ** (degree - k)
        # V = sum_j d_j S_j with S_j the tail sums of the Bernstein basis, d_j >= 0
        tails = np.cumsum(bern[:, ::-1], axis=1)[:, ::-1][:, 1:]
        d, _ = nnls(tails, v)
        coef = np.concatenate([[0.0], np.cumsum(d)])
        rate = BPoly(coef[:, None], [0.0, float(t_end_s)]).derivative()
        return cls(lambda tt: np.maximum(rate(np.clip(tt, 0.0, t_end_s)), 0.0), float(t_end_s))
