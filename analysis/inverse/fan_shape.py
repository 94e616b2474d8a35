"""A shaped stream-tube fan: each streamline's parameters a polynomial in height across the
marker levels instead of free at every level
(:func:`analysis.inverse.stream_tubes.fit_stream_tubes`'s ``degree``; measured in
``docs/uncertainty.md``, session 21, and not the default)."""

from __future__ import annotations

import numpy as np


def shape_expansion(z_m, n_params: int, degree: int) -> np.ndarray:
    """The linear map from a shaped fan's parameters to a fan's
    (:func:`~analysis.inverse.stream_tubes.fit_stream_tubes`'s ``degree``).

    Parameters
    ----------
    z_m : (K,) the fan's levels [m]
    n_params : the fan's parameters, ``K`` times those of a level
    degree : the Legendre polynomials' degree in height, ``0 <= degree < K``

    Returns
    -------
    (n_params, (degree + 1) * n_params / K) array
        ``x = E @ a``: a level's parameter ``c`` is ``sum_d P_d(u_k) a[d, c]`` with ``u`` the
        height mapped onto [-1, 1] (``a`` flattened row by row, as ``x`` is level by level)
    """
    z = np.asarray(z_m, float)
    K = len(z)
    whole = isinstance(degree, int | np.integer) and not isinstance(degree, bool)
    if not (whole and 0 <= degree < K):  # 1.5 would otherwise be read as 1
        raise ValueError(
            f"degree: expected an integer from 0 to {K - 1} (levels - 1), got {degree!r}"
        )
    span = float(z.max() - z.min())
    u = 2 * (z - z.min()) / span - 1 if span > 0 else np.zeros(K)
    L = np.polynomial.legendre.legvander(u, int(degree))
    return np.kron(L, np.eye(n_params // K))
