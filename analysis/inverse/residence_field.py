"""The residence-time field from sparse markers (Zhang 1997, 7.3.2; Fig. 8.12).

The markers sit on a grid: levels ``z_k`` and offsets ``s_j`` from the outlet axis (radii, or
signed ``x`` for planar data). Pooled over the tests, each grid node holds the mean recorded
residence time (a marker that never left counts as leaving at the end of discharge, like the
FCB methods). Two interpolations:

- ``"bilinear"`` Eqs. (7.1)-(7.2): ``T = sum_i N_i T_i``, ``N_i = (1 + xi_i xi)(1 + eta_i eta)/4`` on
  the four surrounding nodes, i.e. linear in ``s`` and in ``z``. Across the FCB it blends the
  short core times into the long feeding-zone ones, so a core path that crosses the blend sees
  times too long for its position and the inferred fully developed FCB is pulled inward
  (Fig. 8.12, 8.5.3).
- ``"jump"``: keeps the jump. At each level the FCB interval is the pair of neighbouring nodes
  whose times differ by more than ``jump_fraction`` of the discharge time (the jump rule). Inside
  it the time is extrapolated linearly from the core side up to the interval's midpoint and from
  the feeding side beyond it (a step at the midpoint, the bilinear distribution of Fig. 8.12);
  between levels the interpolation is linear in ``z`` as before.

Below the lowest level the field falls linearly to 0 at the outlet's height (``z = 0``), the
particle there leaving at once. Beyond the outermost node it is held constant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.core.geometry import header_coordinates
from analysis.core.tracer_groups import times_or_total
from silo_io.residence_table import ResidenceTable


@dataclass(frozen=True)
class ResidenceField:
    """Pooled residence times on the marker grid and their interpolation.

    Attributes
    ----------
    z_m : (K,) level heights [m], ascending
    s_m : (J,) node offsets [m], ascending (planar: signed)
    T_s : (K, J) mean residence time [s]; NaN where no marker sat
    total_time_s : discharge time [s] (never-left markers count as this)
    mode : ``"bilinear"`` or ``"jump"``
    jump_fraction : the jump rule's threshold, a fraction of ``total_time_s``
    """

    z_m: np.ndarray
    s_m: np.ndarray
    T_s: np.ndarray
    total_time_s: float
    mode: str = "bilinear"
    jump_fraction: float = 1 / 3

    @classmethod
    def from_table(
        cls, table: ResidenceTable, total_time_s: float, signed: bool | None = None, **kw
    ) -> ResidenceField:
        """Pool a residence-time table on its grid (offsets rounded to 0.1 mm).

        Parameters
        ----------
        table : the markers
        total_time_s : the whole discharge [s]: a marker that never left counts as this
        signed : keep the sign of the offsets (default: for planar data)
        **kw : the field's ``mode`` and ``jump_fraction``

        Returns
        -------
        ResidenceField
        """
        if signed is None:
            signed = header_coordinates(table.geometry) == "cartesian"
        s = np.round(table.offset_m if signed else np.abs(table.offset_m), 4)
        t = times_or_total(table, total_time_s)
        zs, ss = np.unique(table.z_m), np.unique(s)
        T = np.full((len(zs), len(ss)), np.nan)
        for k, z in enumerate(zs):
            for j, x in enumerate(ss):
                m = (table.z_m == z) & (s == x)
                if m.any():
                    T[k, j] = t[m].mean()
        return cls(zs, ss, T, float(total_time_s), **kw)

    @classmethod
    def from_grid(cls, z_m, s_m, T_s, total_time_s: float, **kw) -> ResidenceField:
        """From a grid such as Table 8.1.

        Parameters
        ----------
        z_m : (K,) level heights [m], ascending
        s_m : (S,) offsets from the axis [m]
        T_s : (K, S) mean residence times [s]; NaN: no marker left (the discharge time)
        total_time_s : the whole discharge [s]
        **kw : the field's ``mode`` and ``jump_fraction``

        Returns
        -------
        ResidenceField
        """
        T = np.where(np.isfinite(T_s), T_s, total_time_s)
        return cls(np.asarray(z_m, float), np.asarray(s_m, float), T, float(total_time_s), **kw)

    def with_mode(self, mode: str) -> ResidenceField:
        """The same field interpolated another way.

        Parameters
        ----------
        mode : ``"bilinear"`` or ``"jump"``

        Returns
        -------
        ResidenceField
        """
        return ResidenceField(
            self.z_m, self.s_m, self.T_s, self.total_time_s, mode, self.jump_fraction
        )

    def steady_equivalent(self, discharge, rate_ref: float) -> ResidenceField:
        """The field in equivalent steady time: each time ``T`` mapped to ``V(T) / rate_ref``, ``V``
        the volume ``discharge`` had discharged by ``T``. In a kinematic flow that scales with the
        rate this is the time the marker would have taken at the constant rate ``rate_ref`` (the
        device of Eq. (7.21)), so steady methods apply to a varying-rate experiment.

        Parameters
        ----------
        discharge : the experiment's :class:`~analysis.models.discharge.Discharge`
        rate_ref : the constant rate [m^3/s; planar m^2/s]

        Returns
        -------
        ResidenceField
        """
        V = np.asarray(discharge.volume_at(np.nan_to_num(self.T_s, nan=0.0)), float)
        T = np.where(np.isfinite(self.T_s), V / rate_ref, np.nan)
        total = float(discharge.volume_at(self.total_time_s)) / rate_ref
        return ResidenceField(self.z_m, self.s_m, T, total, self.mode, self.jump_fraction)

    def level_profile(self, k: int, s) -> np.ndarray:
        """Times along one level, by the field's mode.

        Parameters
        ----------
        k : the level's index
        s : offsets [m]

        Returns
        -------
        numpy.ndarray
            [s]
        """
        if self.mode not in ("bilinear", "jump"):
            raise ValueError(f"mode: expected bilinear or jump, got {self.mode!r}")
        return np.interp(np.asarray(s, float), *self._profile(k))

    def _profile(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Level ``k``'s profile as the nodes of a piecewise-linear function (a jump is two
        nodes one float apart), built once per level: every evaluation is one ``np.interp``.
        A fit calls the field thousands of times (issue 14, scoring in seconds)."""
        cache = self.__dict__.setdefault("_profiles", {})
        if k not in cache:
            cache[k] = self._build_profile(k)
        return cache[k]

    def _build_profile(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        row = self.T_s[k]
        ok = np.isfinite(row)
        x, y = self.s_m[ok], row[ok]
        if len(x) == 0:
            raise ValueError(f"level {k}: no marker with a time")
        if self.mode == "bilinear" or len(x) == 1:
            return x, y
        big = np.abs(np.diff(y)) > self.jump_fraction * self.total_time_s
        xs, ys = [x[0]], [y[0]]
        for j in range(len(x) - 1):
            a, b = x[j], x[j + 1]
            if big[j]:
                mid = (a + b) / 2
                # each half of the interval continues the trend of the nodes on its own side;
                # a side whose own neighbour is across another jump holds the node's value
                sl = (y[j] - y[j - 1]) / (x[j] - x[j - 1]) if j >= 1 and not big[j - 1] else 0.0
                sr = (
                    (y[j + 2] - y[j + 1]) / (x[j + 2] - x[j + 1])
                    if j + 2 < len(x) and not big[j + 1]
                    else 0.0
                )
                left_end = np.nextafter(mid, -np.inf)
                xs += [left_end, mid]
                ys += [y[j] + sl * (left_end - a), y[j + 1] + sr * (mid - b)]
            xs.append(b)
            ys.append(y[j + 1])
        return np.array(xs), np.array(ys)

    def level_mean(self, k: int, a, b, radial: bool = False) -> np.ndarray:
        """The mean of level ``k``'s profile over each interval ``[a, b]``, exactly.

        Planar (``radial`` False) the mean over the offset, ``int_a^b T ds / (b - a)``;
        axisymmetric the mean over the area, ``int_a^b T 2 r dr / (b^2 - a^2)``: in a stream
        tube the speed is uniform across it, so these are the flux means of the time
        (:mod:`analysis.inverse.stream_tubes`). The profile is piecewise linear, so the
        integral is exact, and unlike a mean of samples it is continuous in ``a`` and ``b``
        when either crosses a jump, where a mean of five samples steps by a fifth of the
        jump as one crosses it (issue 14 item 1; what that did and did not change for the
        fan: :data:`analysis.inverse.stream_tubes.TUBE_MEANS`). Beyond the outermost nodes
        the profile is held constant, as :meth:`level_profile` does.

        Parameters
        ----------
        k : the level's index
        a, b : (n,) the intervals' ends [m], ``a <= b``
        radial : weigh by ``2 r`` (axisymmetric tubes)

        Returns
        -------
        numpy.ndarray
            (n,) [s]; where ``b == a``, the time at ``a``
        """
        x, y = self._profile(k)
        a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
        ta, tb = np.interp(a, x, y), np.interp(b, x, y)
        # cumulative integral at the nodes; the node intervals (a jump's is one float wide)
        cum = np.concatenate(
            [[0.0], np.cumsum(_linear_integral(x[:-1], y[:-1], x[1:], y[1:], radial))]
        )
        ia = np.searchsorted(x, a, side="right")  # the first node above a (len(x): none)
        ib = np.searchsorted(x, b, side="right") - 1  # the last node at or below b (-1: none)
        same = ia > ib  # no node inside (a, b]: one linear piece
        na, nb = np.clip(ia, 0, len(x) - 1), np.clip(ib, 0, len(x) - 1)
        split = (
            _linear_integral(a, ta, x[na], y[na], radial)
            + (cum[nb] - cum[na])
            + _linear_integral(x[nb], y[nb], b, tb, radial)
        )
        total = np.where(same, _linear_integral(a, ta, b, tb, radial), split)
        width = (b**2 - a**2) if radial else (b - a)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(width > 0, total / np.where(width > 0, width, 1.0), ta)

    def __call__(self, s, z) -> np.ndarray:
        """Interpolated residence time [s] at offsets ``s`` and heights ``z`` [m]."""
        s, z = np.broadcast_arrays(np.asarray(s, float), np.asarray(z, float))
        flat_s, flat_z = s.ravel(), z.ravel()
        zk = self.z_m
        out = np.empty(flat_s.shape)
        below = flat_z <= zk[0]
        if len(zk) == 1:  # one level: above it, that level's profile
            out[~below] = self.level_profile(0, flat_s[~below])
        else:  # linear in z between the levels around each point
            k = np.clip(np.searchsorted(zk, flat_z) - 1, 0, len(zk) - 2)
            f = np.clip((flat_z - zk[k]) / (zk[k + 1] - zk[k]), 0.0, 1.0)
            for kk in np.unique(k[~below]):
                m = ~below & (k == kk)
                lo = self.level_profile(kk, flat_s[m])
                hi = self.level_profile(kk + 1, flat_s[m])
                out[m] = (1 - f[m]) * lo + f[m] * hi
        if below.any():
            out[below] = (
                self.level_profile(0, flat_s[below]) * np.maximum(flat_z[below], 0.0) / zk[0]
            )
        return out.reshape(s.shape)

    def at_levels_z(self, s, z) -> np.ndarray:
        """Times at nodes ``(s[i], z[i])``; nodes on a marker level use that level's profile directly
        (the common case of a path's nodes).

        Parameters
        ----------
        s, z : the nodes' offsets (n,) (or (P, n), a batch of paths) and heights (n,) [m]

        Returns
        -------
        numpy.ndarray
            (n,) (or (P, n)) [s]
        """
        s, z = np.asarray(s, float), np.asarray(z, float)
        on_level, on, all_on = self._node_levels(z)
        out = np.empty(s.shape)
        for i, k in on_level:
            out[..., i] = np.interp(s[..., i], *self._profile(k))
        if not all_on:
            out[..., ~on] = self(s[..., ~on], np.broadcast_to(z[~on], s[..., ~on].shape))
        return out

    def _node_levels(self, z: np.ndarray):
        """Which nodes at heights ``z`` lie on a marker level (within 1 nm), and which level:
        ``[(node, level), ..]``, the mask of those nodes, and whether all do. Kept for the last
        few ``z``: a path fit asks with the same nodes' heights hundreds of times."""
        cache = self.__dict__.setdefault("_node_levels_cache", {})
        key = z.tobytes()
        if key not in cache:
            hit = np.abs(z[:, None] - self.z_m[None, :]) <= 1e-9
            on = hit.any(axis=1)
            pairs = [(int(i), int(np.argmax(hit[i]))) for i in np.nonzero(on)[0]]
            if len(cache) >= 64:
                cache.clear()
            cache[key] = (pairs, on, bool(on.all()))
        return cache[key]

    def at_levels(self, s_by_level: np.ndarray) -> np.ndarray:
        """Times at the levels themselves (fast path of :meth:`__call__` for nodes on the marker
        levels).

        Parameters
        ----------
        s_by_level : (K, n) offsets at each level [m]

        Returns
        -------
        numpy.ndarray
            (K, n) [s]
        """
        return np.array([np.interp(x, *self._profile(k)) for k, x in enumerate(s_by_level)])


def _linear_integral(a, ya, b, yb, radial: bool):
    """``int_a^b T(u) w(u) du`` of the straight line from ``(a, ya)`` to ``(b, yb)``; ``w`` is 1,
    or ``2 u`` when ``radial`` [s m; radial s m^2]."""
    if radial:
        return (b - a) * (ya * (2 * a + b) + yb * (a + 2 * b)) / 3
    return (b - a) * (ya + yb) / 2
