"""The kinematic velocity fields against the equations they solve (issue 4, item 2).

Sources of the expected values: the continuity equation and the kinematic relation
u = B dw/ds (SPEC 4.4; Zhang 1997 (5.3)-(5.5)); conservation of the discharge rate through
every level; the semi-infinite solutions (Nedderman and Tuzun 1979; Mullins 1972) that the
wall-bounded series must meet near the outlet; and the walls' zero normal velocity.
"""

import math

import numpy as np
import pytest

from analysis.core.geometry import AxisymmetricGeometry, HalfCylinderGeometry, PlanarGeometry
from analysis.models import kinematic as K
from analysis.models.kinematic import semi_infinite_velocity, series_terms, velocity

B = 0.0066
PLANAR = [
    PlanarGeometry(0.65, 0.325),
    PlanarGeometry(0.65, 0.2, 0.05),  # centred, off-centre
    PlanarGeometry(0.65, 0.0325, 0.065),
]  # at the wall
HALF = HalfCylinderGeometry(0.325, 0.065)


@pytest.mark.parametrize("g", PLANAR, ids=["centred-point", "offcentre-finite", "wall-finite"])
@pytest.mark.parametrize("z", [0.002, 0.02, 0.2, 1.0, 3.0])
def test_planar_flux_through_every_level(g, z):
    """int w ds over the width = Q within 1e-6 (the series tail is below tol = 1e-6 of Q/W)."""
    lo, hi = g.wall_offsets_m
    s = np.linspace(lo, hi, 40001)
    u, w = velocity(g, s, z, 1e-3, B)
    assert g.flux(s, w) == pytest.approx(1e-3, rel=2e-6)
    # no flow through the walls
    assert abs(u[0]) < 1e-9 and abs(u[-1]) < 1e-9


@pytest.mark.parametrize("z", [0.002, 0.02, 0.2, 0.87])
def test_axisymmetric_flux_through_every_level(z):
    r = np.linspace(0, HALF.radius_m, 40001)
    u, w = velocity(HALF, r, z, 4.97e-4, B)
    assert HALF.flux(r, w) == pytest.approx(4.97e-4, rel=5e-6)
    assert abs(u[-1]) < 1e-12 and u[0] == 0.0


def _continuity(g, s, z, h=1e-6):
    """Residual of the continuity equation by central differences, relative to |dw/dz|."""

    def f(ss, zz):
        return velocity(g, ss, zz, 1e-3, B, tol=1e-12)

    u_p, _ = f(s + h, z)
    u_m, _ = f(s - h, z)
    _, w_p = f(s, z + h)
    _, w_m = f(s, z - h)
    dwdz = (w_p - w_m) / (2 * h)
    if isinstance(g, PlanarGeometry):
        div = (u_p - u_m) / (2 * h)
    else:
        div = ((s + h) * u_p - (s - h) * u_m) / (2 * h * s)
    return np.abs(div - dwdz) / np.max(np.abs(dwdz))


@pytest.mark.parametrize("g", PLANAR + [HALF], ids=["centred", "offcentre", "wall", "half-cyl"])
def test_continuity_residual(g):
    """du/ds (+ u/s) - dw/dz = 0 at points on both representations (images near the outlet,
    series above): residual below 1e-5 of the largest |dw/dz| (central differences, h = 1 um,
    truncation and round-off both ~1e-7 here)."""
    s = (
        np.array([0.01, 0.05, 0.1, 0.2])
        if not isinstance(g, PlanarGeometry)
        else np.array([-0.1, -0.02, 0.01, 0.05, 0.2]) + 0.0 * g.outlet_centre_m
    )
    lo, hi = (0.0, g.radius_m) if not isinstance(g, PlanarGeometry) else g.wall_offsets_m
    s = s[(s > lo + 1e-3) & (s < hi - 1e-3)]
    for z in (0.03, 0.3, 1.5):
        assert _continuity(g, s, np.full_like(s, z)).max() < 1e-5


def test_kinematic_relation():
    """u = B dw/ds, by central differences (Zhang 1997 (5.3), sign: towards faster material)."""
    for g in (PLANAR[1], HALF):
        s, z, h = np.array([0.03, 0.08, 0.15]), 0.4, 1e-6
        u, _ = velocity(g, s, z, 1e-3, B, tol=1e-12)
        dw = (
            velocity(g, s + h, z, 1e-3, B, tol=1e-12)[1]
            - velocity(g, s - h, z, 1e-3, B, tol=1e-12)[1]
        ) / (2 * h)
        np.testing.assert_allclose(u, B * dw, rtol=1e-6)


def test_series_meets_semi_infinite_near_the_outlet():
    """Planar: the cosine series and the image sum are one field (Poisson summation): they agree
    to 1e-12 of Q/W at the height where the code switches. Axisymmetric: where X = R^2/4Bz
    is 25, the Bessel series (all 4000 terms) equals the semi-infinite solution within the
    wall-reflection bound 2 X exp(-X) = 7e-10 of the mean speed."""
    g = PLANAR[1]
    W, a, D = g.width_m, g.outlet_centre_m, g.outlet_width_m
    z = (W / 4) ** 2 / (2 * B)
    x = np.linspace(0, W, 9)
    im = np.array(K._planar_images(x, np.full(9, z), 1.0, B, W, a, D))
    se = np.array(K._planar_series(x, np.full(9, z), 1.0, B, W, a, D, 400))
    assert np.abs(im - se).max() < 1e-12 / W
    R, q = 0.325, 1.0
    z = R**2 / (4 * B * 25)
    r = np.linspace(0, 0.05, 6)
    us, ws = K._axi_series(r, np.full(6, z), q, B, R, K.N_MAX)
    u2, w2 = semi_infinite_velocity("axisymmetric", r, z, q, B)
    mean = q / (math.pi * R**2)
    assert np.abs(ws - w2).max() < 2 * 25 * math.exp(-25) * mean
    assert np.abs(us - u2).max() < 2 * 25 * math.exp(-25) * mean


def test_number_of_terms_follows_the_accuracy():
    """More terms for a tighter tolerance, and many more than the thesis's 5 low down."""
    g = AxisymmetricGeometry(2.1, 0.48)
    assert series_terms(g, 5.0, 0.0516, 1e-6) > series_terms(g, 5.0, 0.0516, 1e-3) >= 3
    assert series_terms(g, 2.5, 0.0516, 1e-8) > 5
    # near the outlet the semi-infinite solution takes over (0 terms)
    assert series_terms(HALF, 0.01, B, 1e-6) == 0


def test_bad_arguments():
    with pytest.raises(ValueError, match="B_m: expected a kinematic constant > 0"):
        velocity(HALF, 0.1, 0.1, 1e-3, 0.0)
    with pytest.raises(ValueError, match="z_m: expected heights > 0"):
        velocity(HALF, 0.1, 0.0, 1e-3, B)


@pytest.mark.parametrize("g", [PLANAR[1], HALF], ids=["planar-offcentre", "half-cyl"])
def test_B_growing_with_height_solves_its_equations(g):
    """B(z) = B0 (1 + z / z_B) (Choi, Kudrolli and Bazant 2005): the field satisfies continuity
    and u = B(z) dw/ds at the local B, and so dw/dz = B(z) lap w, by central differences
    (residual below 1e-5 of |dw/dz|, as for constant B); the rate passes every level; a very
    large z_B is the constant-B field."""
    zB, h = 0.3, 1e-6
    s = np.array([0.03, 0.08, 0.15])

    def f(ss, zz):
        return velocity(g, ss, zz, 1e-3, B, tol=1e-12, B_height_m=zB)

    for z in (0.05, 0.4, 1.2):
        u, _ = f(s, z)
        dwds = (f(s + h, z)[1] - f(s - h, z)[1]) / (2 * h)
        # 1e-6 of the largest |u| (central differences of a far tail are round-off)
        np.testing.assert_allclose(
            u, B * (1 + z / zB) * dwds, rtol=1e-6, atol=1e-6 * np.max(np.abs(u))
        )
        dwdz = (f(s, z + h)[1] - f(s, z - h)[1]) / (2 * h)
        u_p, u_m = f(s + h, z)[0], f(s - h, z)[0]
        if isinstance(g, PlanarGeometry):
            div = (u_p - u_m) / (2 * h)
        else:
            div = ((s + h) * u_p - (s - h) * u_m) / (2 * h * s)
        assert np.max(np.abs(div - dwdz)) < 1e-5 * np.max(np.abs(dwdz))
    lo, hi = g.wall_offsets_m
    ss = np.linspace(0.0 if not isinstance(g, PlanarGeometry) else lo, hi, 40001)
    assert g.flux(ss, f(ss, 0.5)[1]) == pytest.approx(1e-3, rel=5e-6)
    np.testing.assert_allclose(
        velocity(g, s, 0.4, 1e-3, B, B_height_m=1e9)[1], velocity(g, s, 0.4, 1e-3, B)[1], rtol=1e-8
    )
    with pytest.raises(ValueError, match="B_height_m"):
        velocity(g, s, 0.4, 1e-3, B, B_height_m=0.0)
