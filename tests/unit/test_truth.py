"""Ground-truth extraction on manufactured particle sets with known answers."""

import math

import numpy as np
import pytest

from dem import truth


def _bed(width=0.4, height=0.3, d=0.01, seed=0):
    """A hexagonal packing of equal disks: known packing fraction pi/(2 sqrt 3) = 0.9069."""
    xs, zs = [], []
    dz = d * math.sqrt(3) / 2
    for i in range(int(height / dz)):
        off = d / 2 if i % 2 else 0.0
        for j in range(int(width / d)):
            x = off + (j + 0.5) * d
            if x < width:
                xs.append(x)
                zs.append((i + 0.5) * dz)
    return np.array(xs), np.array(zs), np.full(len(xs), d / 2)


def test_coarse_grain_conserves_area_and_momentum():
    x, z, r = _bed()
    vx, vz = np.sin(x * 20), -np.cos(z * 10)
    grid = truth.CellGrid(0.4, 0.32, 0.02)
    f = truth.coarse_grain(grid, x, z, vx, vz, r)
    cell_area = grid.cell_x**2
    assert f.packing_fraction.sum() * cell_area == pytest.approx(np.sum(np.pi * r**2), rel=1e-12)
    mom = np.nansum(f.vx * f.packing_fraction) * cell_area
    assert mom == pytest.approx(np.sum(np.pi * r**2 * vx), rel=1e-9)
    # interior cells of a hexagonal bed: pi / (2 sqrt 3) within binning noise
    assert truth.initial_packing_fraction(f) == pytest.approx(
        math.pi / (2 * math.sqrt(3)), abs=0.03
    )


def test_fcb_from_manufactured_channel():
    """Particles flow for |x - a| < c(z) = 0.05 + 0.3 z; the boundary must be found there."""
    x, z, r = _bed()
    a = 0.2
    half = 0.05 + 0.3 * z
    inside = np.abs(x - a) < half
    vz = np.where(inside, -0.2, 0.0)
    grid = truth.CellGrid(0.4, 0.32, 0.02)
    f = truth.coarse_grain(grid, x, z, np.zeros_like(x), vz, r, displaced=inside)
    fcb = truth.fcb_truth(grid, f, a, 0.01)
    rows = (grid.z_centres > 0.03) & (grid.z_centres < 0.25)
    want = 0.05 + 0.3 * grid.z_centres[rows]
    # The boundary sits on a cell edge. With the displacement rule (majority of the cell's
    # particles) that is within half a cell plus half a particle (0.01 + 0.005 m); a speed threshold far below the channel
    # speed counts a cell with any flowing particle as flowing: up to one cell (0.02 m)
    # outward. Either way plus the boundary's slope across one row (0.3 * 0.01 m).
    slope = 0.3 * grid.cell_x / 2
    for name, tol in (("displacement", 0.015), ("relative_speed", 0.02), ("absolute_speed", 0.02)):
        left, right = getattr(fcb, name).left_m[rows], getattr(fcb, name).right_m[rows]
        np.testing.assert_allclose(a - left, want, atol=tol + slope + 1e-9)
        np.testing.assert_allclose(right - a, want, atol=tol + slope + 1e-9)


def test_dilation_of_a_thinned_channel():
    x, z, r = _bed()
    inside = np.abs(x - 0.2) < 0.08
    rng = np.random.default_rng(1)
    keep = ~inside | (rng.random(len(x)) > 0.2)  # remove 20 % of the flowing particles
    grid = truth.CellGrid(0.4, 0.32, 0.02)
    f0 = truth.coarse_grain(grid, x, z, 0 * x, 0 * x, r)
    phi0 = truth.initial_packing_fraction(f0)
    vz = np.where(inside, -0.3, 0.0)
    f1 = truth.coarse_grain(grid, x[keep], z[keep], 0 * x[keep], vz[keep], r[keep])
    dil = truth.dilation(f1, phi0, 0.01)
    assert dil.dilation == pytest.approx(0.2, abs=0.04)


def test_kinematic_constant_recovers_B():
    """u = B dw/dx exactly (a Gaussian w profile): the regression returns B at every row."""
    grid = truth.CellGrid(0.4, 0.2, 0.01)
    X, Z = np.meshgrid(grid.x_centres, grid.z_centres)
    B = 0.006
    s2 = 4 * B * (Z + 0.05)
    w = 0.1 / np.sqrt(np.pi * s2) * np.exp(-((X - 0.2) ** 2) / s2)  # planar kinematic solution
    u = B * np.gradient(w, grid.cell_x, axis=1)
    kin = truth.kinematic_constant(grid, u, -w, np.ones_like(w), diameter_m=1e-4)
    good = np.isfinite(kin.B_m)
    assert good.sum() >= 15
    np.testing.assert_allclose(kin.B_m[good], B, rtol=1e-9)


def test_repose_angle_of_manufactured_heaps():
    xs = np.linspace(0.005, 0.595, 60)
    beta = math.radians(32)
    left = np.clip((0.27 - xs) * math.tan(beta), 0, None)
    right = np.clip((xs - 0.33) * math.tan(beta), 0, None)
    ang = truth.repose_angles(xs, left + right, 0.27, 0.33, 0.6, 0.01)
    # both measures are exact on a straight heap (the wall band mean is the band-centre height)
    for k in ("left_deg", "right_deg", "left_fit_deg", "right_fit_deg"):
        assert getattr(ang, k) == pytest.approx(32, abs=0.01)
    # a heap with a vertical cliff at the outlet edge and a plateau: the toe-to-wall angle is
    # the triangle of the same height at the wall; the fit reads the plateau's slope
    cliff = np.where(xs < 0.27, 0.10 + 0.05 * (0.27 - xs), 0.0)
    ang = truth.repose_angles(xs, cliff, 0.27, 0.33, 0.6, 0.01)
    h_wall = np.mean(cliff[(xs > 0.02) & (xs < 0.05)])
    assert ang.left_deg == pytest.approx(math.degrees(math.atan(h_wall / (0.27 - 0.035))), abs=1e-9)
    assert ang.left_fit_deg == pytest.approx(math.degrees(math.atan(0.05)), abs=0.01)
    assert math.isnan(ang.right_deg)  # no heap on the right


def test_discharge_rate_linear():
    t = np.arange(1000) / 250.0
    r = truth.discharge_rate(t)
    assert r.rate_per_s == pytest.approx(250.0, rel=1e-6) and r.r2 > 0.9999


def test_surface_profile():
    x, z, r = _bed()
    xs, zs = truth.surface_profile(x, z, r, 0.4, 0.01)
    assert len(xs) == 40
    assert zs.max() == pytest.approx(z.max() + 0.005)


def test_discharge_rate_of_exits_all_in_one_step_is_nan_not_a_crash():
    """A bed that left in one step (particles through a wall) has no steady rate; the run
    must still finish and say so (it used to raise in scipy's linregress)."""
    r = truth.discharge_rate(np.full(500, 0.001))
    assert math.isnan(r.rate_per_s) and math.isnan(r.r2)
