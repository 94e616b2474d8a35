"""Discharge-rate correlations (Zhang 1997, §3.8, Eqs. (3.1)-(3.7)) and the 2-D Beverloo fit.

Mass rates W [kg/s] for a circular outlet of diameter D [m]; x is the mean particle size [m],
rho_b the bulk and rho_s the particle density [kg/m^3], beta the angle of repose [deg].
The thesis's rule for its semicircular outlet (§3.8): the volumetric rate is 80 % of half the
circular outlet's (:func:`semicircle_volume_rate`), with rho_b = 0.52 rho_s.

For planar silos the slot form ``Q = C sqrt(g) (D - k x)^1.5`` [m^2/s per unit depth] is fitted
to rates at several outlet widths (:func:`fit_beverloo_2d`); C and k are not assumed.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import OptimizeResult, least_squares

G = 9.81


def deming_mehring(D, x, rho_b, beta_deg, alpha_deg=None):
    """Eq. (3.1), with Eq. (3.2) alpha = 180 - 2 beta for a flat bottom when alpha is not given.

    Parameters
    ----------
    D : outlet diameter [m]
    x : mean particle size [m]
    rho_b : bulk density [kg/m^3]
    beta_deg : angle of repose [deg]
    alpha_deg : hopper angle [deg] (None: the flat-bottom Eq. (3.2))

    Returns
    -------
    float
        mass rate [kg/s]
    """
    a = 180.0 - 2 * beta_deg if alpha_deg is None else alpha_deg
    tb = math.tan(math.radians(beta_deg))
    den = (34.6 + (67.4 + 444 * math.sin(math.radians(a / 2))) * (x / D + 0.130 - 0.161 * tb)) * tb
    return 52.7 * D**2.5 * rho_b / den


def fowler_glastonbury(D, x, rho_b):
    """Eq. (3.3) as printed: 0.059 pi D^2 sqrt(2 g D) rho_b (D/x)^0.185 (rho_b outside the root).

    Parameters
    ----------
    D : outlet diameter [m]
    x : mean particle size [m]
    rho_b : bulk density [kg/m^3]

    Returns
    -------
    float
        mass rate [kg/s]
    """
    return 0.059 * math.pi * D**2 * math.sqrt(2 * G * D) * rho_b * (D / x) ** 0.185


def beverloo(D, x, rho_b, k=1.4, C=0.58):
    """Eq. (3.4): C rho_b sqrt(g) (D - k x)^2.5.

    Parameters
    ----------
    D : outlet diameter [m]
    x : mean particle size [m]
    rho_b : bulk density [kg/m^3]
    k, C : the empty-annulus and discharge coefficients [-]

    Returns
    -------
    float
        mass rate [kg/s]
    """
    return C * rho_b * math.sqrt(G) * (D - k * x) ** 2.5


def brown_richards(D, x, rho_s, k=1.4):
    """Eq. (3.5): (sqrt 2 / 15) pi rho_s sqrt(g) (D - k x)^2.5.

    Parameters
    ----------
    D : outlet diameter [m]
    x : mean particle size [m]
    rho_s : particle density [kg/m^3]
    k : the empty-annulus coefficient [-]

    Returns
    -------
    float
        mass rate [kg/s]
    """
    return math.sqrt(2) / 15 * math.pi * rho_s * math.sqrt(G) * (D - k * x) ** 2.5


def harmens(D, x, rho_s, beta_deg):
    """Eq. (3.6).

    Parameters
    ----------
    D : outlet diameter [m]
    x : mean particle size [m]
    rho_s : particle density [kg/m^3]
    beta_deg : angle of repose [deg]

    Returns
    -------
    float
        mass rate [kg/s]
    """
    r = (x / D) ** 1.5
    bracket = 0.505 - 0.160 * math.tan(math.radians(beta_deg)) - 0.38 * r / (0.045 + r)
    return 0.25 * math.pi * D**2 * rho_s * math.sqrt(G * D) * bracket


def al_din_gunn(D, x, rho_b, Fp=1.0):
    """Eq. (3.7) as printed: 0.406 Fp rho_b sqrt(g) (D/4) (D - x)^2.5 (D/x)^0.154.

    Parameters
    ----------
    D : outlet diameter [m]
    x : mean particle size [m]
    rho_b : bulk density [kg/m^3]
    Fp : the particle-shape factor [-]

    Returns
    -------
    float
        the printed form's value [kg/s per m of D/4: the report multiplies by pi / D]
    """
    return 0.406 * Fp * rho_b * math.sqrt(G) * D / 4 * (D - x) ** 2.5 * (D / x) ** 0.154


def semicircle_volume_rate(W_circular: float, rho_b: float) -> float:
    """The thesis's semicircular-outlet rule (§3.8): 80 % of half the circular rate.

    Parameters
    ----------
    W_circular : the circular outlet's mass rate [kg/s]
    rho_b : bulk density [kg/m^3]

    Returns
    -------
    float
        volumetric rate [m^3/s]
    """
    return 0.8 * 0.5 * W_circular / rho_b


def beverloo_2d(D, x, C, k):
    """Slot (planar) Beverloo form: C sqrt(g) (D - k x)^1.5.

    Parameters
    ----------
    D : outlet width(s) [m]
    x : particle size [m]
    C, k : the discharge and empty-annulus coefficients [-]

    Returns
    -------
    float or numpy.ndarray
        volumetric rate per unit depth [m^2/s] (0 where D <= k x)
    """
    return C * math.sqrt(G) * np.clip(np.asarray(D, float) - k * x, 0, None) ** 1.5


def fit_beverloo_2d(D_m, rate_m2_per_s, x_m: float, x0=(0.6, 1.5)) -> tuple[dict, OptimizeResult]:
    """Fit C and k of the slot form to measured rates at several outlet widths.

    The rate is linear in C and monotonic in k, so the start does not matter within the bounds
    (tested from 0.3 and 3 x the answer).

    Parameters
    ----------
    D_m : outlet widths [m], at least three
    rate_m2_per_s : the measured rate at each [m^2/s per unit depth]
    x_m : particle size [m]
    x0 : the start (C, k) [-]

    Returns
    -------
    params : dict
        ``C``, ``k`` and their standard errors ``C_stderr``, ``k_stderr`` [-]
    result : scipy.optimize.OptimizeResult
        the least-squares fit

    Raises
    ------
    RuntimeError
        when the fit fails or fewer than three widths are given
    """
    D, Q = np.asarray(D_m, float), np.asarray(rate_m2_per_s, float)
    if len(D) < 3:
        raise RuntimeError(
            f"fit_beverloo_2d: expected rates at 3 or more outlet widths, got {len(D)}"
        )
    res = least_squares(
        lambda p: beverloo_2d(D, x_m, p[0], p[1]) - Q,
        x0=np.clip(np.asarray(x0, float), [1e-6, 0.0], [10.0, D.min() / x_m * 0.999]),
        bounds=([0, 0], [10, D.min() / x_m]),
    )
    if not res.success:
        raise RuntimeError(f"fit_beverloo_2d: {res.message}")
    dof = max(len(D) - 2, 1)
    s2 = float(res.fun @ res.fun) / dof
    cov = np.linalg.pinv(res.jac.T @ res.jac) * s2
    C, k = res.x
    return {
        "C": float(C),
        "k": float(k),
        "C_stderr": float(math.sqrt(cov[0, 0])),
        "k_stderr": float(math.sqrt(cov[1, 1])),
    }, res
