"""Inverse analysis on manufactured residence times (issue 5, item 4).

The "measured" times are the steady kinematic model's own transit times
(:func:`engineering_model.predict` with ``surface=False``, B = 6.6 mm) on a marker grid of
8 levels (100 mm apart) and 25 mm (planar) or 25 mm (radial) spacing, so the true paths and
velocities are known exactly (:mod:`analysis.models.kinematic`).

Tolerances and why:

- stream tubes (8 tubes, planar equal flux shares, the fan holding 90 % of the flow): the
  inner streamlines within 0.05 of the silo's width (planar) or radius; the speed at the
  tube's middle within 12 % of the field in the four planar tubes carrying the central half
  of the fan's flux (measured: at most 6.5 % concentric, 9.4 % eccentric; with the cosine
  shares before session 16, in the central 70 %, 10.4 %), and within 15 % in the four innermost axisymmetric tubes
  (38 % of the flux) at z = 0.2-0.6 m (measured: at most 9.4 %; 13-24 % at 0.7-0.8 m). Evaluated at the *true*
  streamlines the discretised model itself is off by 2-8 % in those tubes (trapezoidal tube
  volumes between levels 100 mm apart, linear interpolation of the times between markers, the
  converging piece below the lowest level). A tube's speed is a derivative of the times (its
  width), so it is noisier than the streamlines; the outer tubes' lateral spread is only weakly
  determined by the times (up to 25-50 % off in speed), so they are reported, not asserted.
- the thesis's single path: exact (F = 0) fits, yet right only next to the axis; off the axis
  and on planar data it is wrong, shown as expected failures with the reason.
"""

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from analysis.core.geometry import HalfCylinderGeometry, PlanarGeometry
from analysis.inverse.residence_field import ResidenceField
from analysis.inverse.single_path import fit_path, velocity_profile
from analysis.inverse.stream_tubes import fit_stream_tubes
from analysis.models.discharge import Discharge
from analysis.models.engineering_model import predict
from analysis.models.kinematic import velocity

B = 0.0066
Z = np.arange(1, 9) / 10


def _field(g, Q, offsets):
    S, ZZ = np.meshgrid(offsets, Z)
    p = predict(
        g,
        S.ravel(),
        ZZ.ravel(),
        B_m=B,
        top_layer_m=0.0,
        fill_height_m=0.9,
        repose_deg=30.0,
        discharge=Discharge(Q, 1e9),
        surface=False,
    )
    return ResidenceField.from_grid(Z, offsets, p.residence_s.reshape(S.shape), 1e9)


def _true_streamlines(g, Q, psi_frac, share):
    out = []
    planar = isinstance(g, PlanarGeometry)
    for z in Z:
        lo, hi = g.wall_offsets_m if planar else (0.0, g.radius_m)
        s = np.linspace(lo, hi, 20001)
        _, w = velocity(g, s, np.full_like(s, z), Q, B)
        dens = w if planar else 2 * np.pi * s * w * g.fraction
        F = cumulative_trapezoid(dens, s, initial=0.0) / Q
        q = (1 - share) / 2 + share * psi_frac if planar else share * psi_frac
        out.append(np.interp(q, F, s))
    return np.array(out)


#: geometry, rate, marker offsets, (tubes, levels) asserted, speed tolerance
CASES = {
    "planar-concentric": (
        PlanarGeometry(0.65, 0.325, 0.04),
        1e-3,
        np.linspace(-0.3, 0.3, 25),
        (slice(2, 6), range(1, 8)),
        0.12,
    ),
    "planar-eccentric": (
        PlanarGeometry(0.65, 0.15, 0.04),
        1e-3,
        np.linspace(-0.14, 0.48, 25),
        (slice(2, 6), range(1, 8)),
        0.12,
    ),
    "half-cylinder": (
        HalfCylinderGeometry(0.325, 0.0),
        4.97e-4,
        np.linspace(0.0, 0.3, 13),
        (slice(0, 4), range(1, 6)),
        0.15,
    ),
}


def _recover(case, starts=None, tube_mean="sampled"):
    g, Q, offsets, (inner, levels), tol = CASES[case]
    share, J = 0.9, 8
    fit = fit_stream_tubes(
        g,
        _field(g, Q, offsets),
        share * Q,
        n_tubes=J,
        flux_share=share,
        starts=starts,
        tube_mean=tube_mean,
    )
    planar = isinstance(g, PlanarGeometry)
    j = np.arange(J + 1) / J
    psi = j if planar else np.sin(np.pi * j / 2)  # planar: equal shares (PLANAR_SHARES)
    true = _true_streamlines(g, Q, psi, share)
    width = g.width_m if planar else g.radius_m
    lines_in = slice(2, 7) if planar else slice(0, 7)
    assert np.abs(fit.streamlines_m[1:, lines_in] - true[1:, lines_in]).max() < 0.05 * width
    for k in levels:
        z = Z[k]
        w_true = velocity(g, fit.mid_m[k, inner], np.full(fit.mid_m[k, inner].shape, z), Q, B)[1]
        np.testing.assert_allclose(fit.speed_m_s[k, inner], w_true, rtol=tol)
    # the fluxes sum to the rate given (the dilation-corrected rate for real data)
    assert fit.flux.sum() == pytest.approx(share * Q)


@pytest.mark.parametrize("case", CASES)
def test_stream_tubes_recover_paths_and_speeds(case):
    """The fan from its centre-line start recovers the manufactured field."""
    _recover(case)


@pytest.mark.parametrize("case", ["planar-concentric", "half-cylinder"])
def test_stream_tubes_with_exact_tube_means_recover_paths_and_speeds(case):
    """The fan with the exact flux mean across each tube (``tube_mean="exact"``, the planar
    and the area-weighted mean) recovers the manufactured field to the same tolerances. Not
    the eccentric one: a core tube's speed there is 12.6 % off against the 12 % (the sampled
    mean's at most 10.4 %), one reason it is not the default (stream_tubes.TUBE_MEANS)."""
    _recover(case, tube_mean="exact")


@pytest.mark.parametrize("tube_mean", ["sampled", "exact"])
def test_tube_means_take_off_the_time_stood_still(tube_mean):
    """A stood-still time Eq. (7.15) of s-dependent shape comes off each tube's measured mean
    as its own mean over the tube's five samples, in either mode (Table 8.1, a fan of 4)."""
    from analysis.inverse.stream_tubes import _TUBE_SAMPLES, _Fan
    from analysis.thesis.tables import load_table_8_1

    t = load_table_8_1()
    f = ResidenceField.from_grid(t["z_m"], t["r_m"], t["residence_s"], 246.0, mode="jump")
    g = HalfCylinderGeometry(0.325, 0.0)
    fan = _Fan(g, len(f.z_m))
    lines = np.sqrt(np.linspace(0.0, 0.2**2, 5))[None, :] * np.ones((len(f.z_m), 1))
    plain = fan.tube_means(f, f.z_m, lines, tube_mean)
    still = fan.tube_means(f, f.z_m, lines, tube_mean, stationary_s=lambda s, z: 10 * s + z)
    pts = fan.samples(lines)
    expect = (10 * pts + f.z_m[:, None]).reshape(len(f.z_m), 4, len(_TUBE_SAMPLES)).mean(axis=2)
    np.testing.assert_allclose(plain - still, expect, rtol=1e-12)


def test_an_unknown_tube_mean_is_named():
    g, Q, offsets, *_ = CASES["planar-concentric"]
    with pytest.raises(ValueError, match=r"tube_mean: expected one of \('sampled', 'exact'\)"):
        fit_stream_tubes(g, _field(g, Q, offsets), Q, tube_mean="midpoint")


def test_unknown_planar_shares_are_named():
    g, Q, offsets, *_ = CASES["planar-concentric"]
    with pytest.raises(ValueError, match=r"planar_shares: expected one of \('equal', 'cosine'\)"):
        fit_stream_tubes(g, _field(g, Q, offsets), Q, planar_shares="sine")


def test_the_planar_fan_shares_its_flux_equally_and_the_cosine_option_does_not():
    """PLANAR_SHARES: the default fan's tube fluxes are equal (to 1e-15 of the total); with
    "cosine" the edge tubes carry (1 - cos(pi / J)) / 2 of it each, 15 % for 4 tubes."""
    g, Q, offsets, *_ = CASES["planar-concentric"]
    field = _field(g, Q, offsets)
    equal = fit_stream_tubes(g, field, Q, n_tubes=4)
    np.testing.assert_allclose(equal.flux, Q / 4, rtol=1e-15)
    cosine = fit_stream_tubes(g, field, Q, n_tubes=4, planar_shares="cosine")
    edge = (1 - np.cos(np.pi / 4)) / 2
    np.testing.assert_allclose(cosine.flux, Q * np.array([edge, 0.5 - edge, 0.5 - edge, edge]))


#: the starts over which the stream-tube fit's start dependence was measured (docs/inverse.md)
WIDE_STARTS = (0.1, 0.2, 0.3, 0.5, 1.0, 2.0)


def test_the_lowest_cost_eccentric_fan_recovers_the_speeds():
    """With equal flux shares (PLANAR_SHARES) the lowest-cost fan of the wide starts
    recovers the manufactured eccentric field (with the cosine shares before session 16 it
    put the speeds 21 % off); on the DEM runs the lowest cost is still not the nearest the
    truth, so a multi-start is still not the default (START_FACTORS)."""
    _recover("planar-eccentric", starts=WIDE_STARTS)


def test_single_path_next_to_the_axis():
    """Axisymmetric, r0 = 10 mm at z = 0.6 m: the fitted start speed within 3 % of the field's."""
    g, Q = HalfCylinderGeometry(0.325, 0.0), 4.97e-4
    field = _field(g, Q, np.linspace(0.0, 0.3, 13))
    p = fit_path(g, field, 0.01, np.arange(6, 0, -1) / 10)
    w = velocity(g, 0.01, 0.6, Q, B)[1]
    assert p.v_z0 == pytest.approx(float(w), rel=0.03) and p.F < 1e-6


@pytest.mark.xfail(
    strict=True,
    reason="the single path's straight-segment parallel flow gives "
    "w = c/r along each segment, not the kinematic field: the times are fitted "
    "exactly (F = 0) on the wrong path, 30-80 % off in speed 30-70 mm off the axis",
)
def test_single_path_off_the_axis_axisymmetric():
    g, Q = HalfCylinderGeometry(0.325, 0.0), 4.97e-4
    field = _field(g, Q, np.linspace(0.0, 0.3, 13))
    r0 = np.array([0.03, 0.05, 0.07])
    v, fits = velocity_profile(g, field, np.arange(6, 0, -1) / 10, r0)
    np.testing.assert_allclose(v, velocity(g, r0, np.full(3, 0.6), Q, B)[1], rtol=0.15)


@pytest.mark.xfail(
    strict=True,
    reason="planar single path: on a straight segment continuity "
    "makes w constant, so the path cannot speed up as it converges on the outlet; "
    "the fitted speeds are ~50 % above the field's even on the axis",
)
def test_single_path_planar():
    g, Q = PlanarGeometry(0.65, 0.325, 0.0), 1e-3
    field = _field(g, Q, np.linspace(-0.3, 0.3, 25))
    r0 = np.array([0.01, 0.05])
    v, _ = velocity_profile(g, field, np.arange(6, 0, -1) / 10, r0)
    np.testing.assert_allclose(v, velocity(g, r0, np.full(2, 0.6), Q, B)[1], rtol=0.15)


def test_jump_preserving_field():
    """The jump interpolation holds each side's own trend up to the interval's middle (Fig. 8.12):
    Table 8.1 level 1 between r = 60 mm (2.6 s) and 120 mm (157 s)."""
    from analysis.thesis.tables import load_table_8_1

    t = load_table_8_1()
    f = ResidenceField.from_grid(t["z_m"], t["r_m"], t["residence_s"], 246.0, mode="jump")
    lin = f.with_mode("bilinear")
    s = np.array([0.08, 0.1])
    # bilinear blends: 2.6 + (157 - 2.6) (20/60) = 54.1 s at 80 mm; the jump field keeps the
    # core's trend (2.6 + (2.6 - 1.4)/60 x 20 = 3.0 s) below the middle, 90 mm
    assert lin.level_profile(0, s)[0] == pytest.approx(2.6 + 154.4 / 3, rel=1e-9)
    assert f.level_profile(0, s)[0] == pytest.approx(3.0, rel=1e-9)
    assert f.level_profile(0, s)[1] > 100.0


@pytest.mark.parametrize("radial", [False, True])
def test_level_mean_is_the_exact_mean_of_the_profile(radial):
    """ResidenceField.level_mean against Simpson's rule on a fine grid of the piecewise-linear
    profile (Table 8.1, three jump-mode levels; intervals reaching past the outermost node,
    where the profile is held). A jump inside an interval limits the quadrature: 1e-3 s on
    4e5 panels; where the interval holds none, the mean of a line is exact."""
    from scipy.integrate import simpson

    from analysis.thesis.tables import load_table_8_1

    t = load_table_8_1()
    f = ResidenceField.from_grid(t["z_m"], t["r_m"], t["residence_s"], 246.0, mode="jump")
    rng = np.random.default_rng(3)
    a = rng.uniform(0.0, 0.25, 40)
    b = a + rng.uniform(1e-4, 0.15, 40)
    for k in range(3):
        got = f.level_mean(k, a, b, radial)
        for ai, bi, gi in zip(a, b, got):
            u = np.linspace(ai, bi, 400_001)
            w = 2 * u if radial else np.ones_like(u)
            want = simpson(f.level_profile(k, u) * w, x=u) / simpson(w, x=u)
            assert gi == pytest.approx(want, abs=2e-3)
    # an interval of zero width: the time there
    assert f.level_mean(0, [0.07], [0.07], radial)[0] == f.level_profile(0, [0.07])[0]


def test_level_mean_is_continuous_across_a_jump():
    """A stream tube's measured time is the exact mean across it, so moving its side across
    the jump-mode field's jump (Table 8.1 level 1: 3.2 s to 127.5 s at 90 mm, the middle of
    60-120 mm) moves it continuously, by at most the largest time x the move / the width
    (157 s x 1e-10 m / 40 mm), where a mean of five samples steps by a fifth of the jump."""
    from analysis.thesis.tables import load_table_8_1

    t = load_table_8_1()
    f = ResidenceField.from_grid(t["z_m"], t["r_m"], t["residence_s"], 246.0, mode="jump")
    x, y = f._profile(0)
    mid = x[np.argmax(np.diff(y))]  # the jump's lower node
    a = mid - 0.04
    b = mid + np.linspace(-1e-9, 1e-9, 21)
    means = f.level_mean(0, np.full_like(b, a), b)
    assert np.max(np.abs(np.diff(means))) < 157 * 1e-10 / 0.04 * 1.01
    # the outermost of five samples (at 0.9 of the width) reaches the jump at b = a + 0.04/0.9
    cross = a + 0.04 / 0.9
    frac = (np.arange(5) + 0.5) / 5
    sampled = [f.level_profile(0, a + frac * (e - a)).mean() for e in (cross - 1e-9, cross + 1e-9)]
    exact = f.level_mean(0, [a, a], [cross - 1e-9, cross + 1e-9])
    assert sampled[1] - sampled[0] == pytest.approx((127.5 - 3.2) / 5, abs=0.1)
    assert abs(exact[1] - exact[0]) < 2e-9 * 157 / 0.04  # the bound above, for a 2e-9 m move


def test_varying_rate_7_21():
    """(7.21): with a rate q(t), moving times are discharged volume over the initial rate; a
    constant rate leaves them unchanged, and q(t) = q0 (1 + t / T) maps a time t to
    t + t^2 / 2T."""
    from analysis.inverse.single_path import _measured

    g = HalfCylinderGeometry(0.325, 0.0)
    field = _field(g, 4.97e-4, np.linspace(0.0, 0.3, 13))
    r = np.array([0.05, 0.04, 0.03, 0.0])
    z = np.array([0.3, 0.2, 0.1, 0.0])
    plain = _measured(field, r, z, 0.0, None)
    same = _measured(field, r, z, 0.0, Discharge(4.97e-4, 5000.0))
    np.testing.assert_allclose(same, plain, rtol=1e-9)
    T = 1000.0
    var = _measured(field, r, z, 0.0, Discharge(lambda t: 4.97e-4 * (1 + t / T), 5000.0))
    T_nodes = np.concatenate([field.at_levels_z(r[:-1], z[:-1]), [0.0]])
    V = T_nodes + T_nodes**2 / (2 * T)
    # Discharge tabulates int q dt on 4001 times and interpolates linearly: 1e-4 relative
    np.testing.assert_allclose(var, V[0] - V[1:], rtol=1e-4)


def test_planar_fcb_volume_balance():
    """The planar time-dependent FCB: the flow area of two vertical branches at +-c up to the
    top node z0, closed to the crater's rims, is the rectangle 2 c z0 plus the region above (a
    trapezoid to the rims, and the band up to H), by construction; and the balance picks the
    trial whose dQ changes sign."""
    from analysis.inverse.planar_fcb import planar_flow_volume
    from analysis.inverse.single_path import PathFit

    g = PlanarGeometry(0.6, 0.3, 0.0)
    z = np.array([0.4, 0.2, 0.0])
    c = 0.1
    left = PathFit(np.array([-c, -c, -c]), z, 0.01, 0.0, None, None, None)
    right = PathFit(np.array([c, c, c]), z, 0.01, 0.0, None, None, None)
    H, beta = 0.6, 45.0
    h_c = 0.1  # rims at +-0.1 m, at height 0.6 m
    got = planar_flow_volume(g, left, right, H, h_c, beta)
    # below z0: 2c x 0.4; z0 -> rim (0.4 -> 0.6) the width stays 2c (rims at +-c): 2c x 0.2
    assert got == pytest.approx(2 * c * 0.6, rel=1e-9)


def test_fully_developed_by_influx():
    """(7.20): the first time within eps_q of q_exit after (1 - psi); the thesis's own numbers
    (8.25)-(8.27), q = 5.83e5 mm^3/s at 20 s, psi = 17.7 %, q_exit = 4.97e5: 3.4 %."""
    from analysis.inverse.single_path import fully_developed_fcb

    fd = fully_developed_fcb({10: 3.0e-4, 20: 5.83e-4}, 0.177, 4.97e-4)
    assert fd.time_s == 20
    assert fd.checks[20].relative_difference == pytest.approx(0.034, abs=0.001)
    assert fully_developed_fcb({10: 3.0e-4}, 0.177, 4.97e-4).time_s is None


@pytest.mark.parametrize("r0", [0.05, 0.10, 0.15])
def test_path_fit_multi_start_keeps_the_lowest_F(r0):
    """Issue 14 item 1: F Eq. (7.13) has several minima on Table 8.1 (from r0 = 50 mm: 0.41 s^2
    from the documented start, 0.14 from 0.3 x it), so fit_path searches from the start and
    from it scaled by 0.3 and 3: its F is at most the single start's (1e-9 relative), and a
    restart from 0.3 x or 3 x its own solution lowers F by under 1 % (the piecewise-linear
    field makes F non-smooth where a node crosses a marker column, so the solver stops
    within about 0.1 % of the basin's floor)."""
    from analysis.core.geometry import HalfCylinderGeometry
    from analysis.thesis.tables import load_table_8_1

    t81 = load_table_8_1()
    field = ResidenceField.from_grid(t81["z_m"], t81["r_m"], t81["residence_s"], 246.0)
    half = HalfCylinderGeometry(0.325, 0.065)
    zn = np.arange(7, 0, -1) / 10
    best = fit_path(half, field, r0, zn)
    single = fit_path(half, field, r0, zn, multi_start=False)
    assert best.F <= single.F * (1 + 1e-9)
    x = best.result.x
    for f in (0.3, 3.0):
        x0 = np.concatenate([[x[0] * f], np.clip(x[1:] * f, 1e-6, 0.325)])
        other = fit_path(half, field, r0, zn, x0=x0, multi_start=False)
        assert best.F <= other.F * 1.01 + 1e-12
    if r0 == 0.05:
        assert single.F > 0.4 and best.F < 0.14


@pytest.mark.parametrize("case", ["planar-concentric", "half-cylinder"])
def test_stream_tube_edge_interval_holds_the_noise_free_edge_about_as_often_as_it_says(case):
    """Under the model (manufactured times with 5 % Gaussian scatter, 8 draws), the 90 %
    linearised interval on the fan's edges (StreamTubeFit.edge_interval) holds the edges of
    the noise-free fit in 0.75-1.0 of levels and sides (measured 0.98 planar, 0.82 half
    cylinder over 12 draws): the residual scatter sets its width, not only the Jacobian."""
    g, Q, offsets, _, _ = CASES[case]
    clean = _field(g, Q, offsets)
    share = 0.9
    one = dict(n_tubes=4, flux_share=share)
    edges = fit_stream_tubes(g, clean, share * Q, **one).fcb_m
    rng = np.random.default_rng(1)
    covered = n = 0
    for _ in range(8):
        T = np.asarray(clean.T_s) * (1 + 0.05 * rng.standard_normal(np.shape(clean.T_s)))
        noisy = ResidenceField.from_grid(Z, offsets, T, 1e9)
        iv = fit_stream_tubes(g, noisy, share * Q, **one).edge_interval()
        for b, e in edges.items():
            covered += int(np.sum((np.abs(e) >= iv.lo_m[b]) & (np.abs(e) <= iv.hi_m[b])))
            n += len(e)
    assert 0.75 <= covered / n <= 1.0


def test_stream_tube_edge_interval_matches_a_finite_difference_through_the_fan():
    """The interval's half width is t_0.95 x sqrt(g^T C g): with the gradient g of the right
    edge taken by finite differences through the fan's parametrisation (not the analytic one
    edge_interval uses) and C = s^2 (J^T J)^+ from the fit's residuals, the half widths agree
    to 1e-5. On these manufactured times (linear between the marker columns) the one-sided
    Jacobian the interval uses is the optimiser's own to 1e-4 (both are the same
    derivative), but for at most one residual, whose tube-mean sample sits within the
    optimiser's step of a marker column, where the field's slope changes."""
    from scipy import stats

    from analysis.inverse.stream_tubes import _Fan, one_sided_jacobian

    g, Q, offsets, _, _ = CASES["planar-concentric"]
    fit = fit_stream_tubes(g, _field(g, Q, offsets), 0.9 * Q, n_tubes=4, flux_share=0.9)
    iv = fit.edge_interval()
    res = fit.result
    J = one_sided_jacobian(fit.residuals, res.x)
    off = np.abs(J - res.jac) > 1e-4 * np.abs(res.jac).max()
    assert len(np.unique(np.nonzero(off)[0])) <= 1
    m, n = J.shape
    C = 2 * res.cost / (m - n) * np.linalg.pinv(J.T @ J)
    fan, x, h = _Fan(g, len(fit.z_m)), np.asarray(res.x, float), 1e-7
    for k in range(len(fit.z_m)):
        grad = np.array(
            [
                (fan.lines(x + h * e)[k, -1] - fan.lines(x - h * e)[k, -1]) / (2 * h)
                for e in np.eye(n)
            ]
        )
        half = (iv.hi_m["right"][k] - iv.lo_m["right"][k]) / 2
        want = stats.t.ppf(0.95, m - n) * np.sqrt(grad @ C @ grad)
        assert half == pytest.approx(want, rel=1e-5)


def test_the_interval_jacobian_takes_the_slope_beside_a_jump_not_across_it():
    """one_sided_jacobian: residuals with unit slopes and a jump of 1 just above x in the
    first parameter (as the jump-mode field's level profiles have, two nodes one float apart):
    the forward difference across it would be 1 / 1e-6 = 1e6; the backward one, the slope,
    is taken. Where neither side jumps, both differences are the slope (to rounding)."""
    from analysis.inverse.stream_tubes import one_sided_jacobian

    x0 = np.array([0.3, -2.0])

    def fun(x):
        jump = 1.0 if x[0] > x0[0] + 1e-9 else 0.0
        return np.array([2 * x[0] + jump, 3 * x[1], x[0] - x[1]])

    J = one_sided_jacobian(fun, x0)
    np.testing.assert_allclose(J, [[2, 0], [0, 3], [1, -1]], rtol=1e-6, atol=1e-6)


def test_the_fan_keeps_the_lowest_cost_of_its_starts():
    """With several starts fit_stream_tubes keeps the lowest cost (issue 14 item 1); on the
    eccentric manufactured field the starts end at different costs: the fit's answer depends
    on its start (docs/inverse.md)."""
    g, Q, offsets, _, _ = CASES["planar-eccentric"]
    field, kw = _field(g, Q, offsets), dict(n_tubes=4, flux_share=0.9)
    fit = fit_stream_tubes(g, field, 0.9 * Q, starts=WIDE_STARTS, **kw)
    singles = {k: fit_stream_tubes(g, field, 0.9 * Q, starts=(k,), **kw) for k in WIDE_STARTS}
    costs = {k: f.result.cost for k, f in singles.items()}
    assert fit.start_costs == pytest.approx(costs, rel=1e-12)
    best = min(costs, key=costs.get)
    assert fit.result.cost == pytest.approx(costs[best], rel=1e-12)
    np.testing.assert_allclose(fit.streamlines_m, singles[best].streamlines_m, rtol=1e-12)
    assert max(costs.values()) > 1.2 * min(costs.values())


@pytest.mark.parametrize("degree", [0, 1, 2])
def test_a_shaped_fan_s_parameters_are_polynomials_of_its_degree_in_height(degree):
    """fit_stream_tubes(degree=D) (benchmarks/fan_starts.py --degree, docs/uncertainty.md
    session 21): every parameter of the fitted fan (a left edge, a log width) is a polynomial
    of degree D in height across the levels, to rounding (a least-squares polynomial of that
    degree leaves a residual below 1e-9 of the parameters' size), and it is fitted at all
    (its cost below the starting fan's)."""
    g, Q, offsets, _, _ = CASES["planar-concentric"]
    field, kw = _field(g, Q, offsets), dict(n_tubes=4, flux_share=0.9, degree=degree)
    fit = fit_stream_tubes(g, field, 0.9 * Q, **kw)
    x = np.asarray(fit.result.x).reshape(len(Z), -1)
    coef = np.polynomial.polynomial.polyfit(Z, x, degree)
    left = x - np.polynomial.polynomial.polyval(Z, coef).T
    assert np.max(np.abs(left)) < 1e-9 * np.max(np.abs(x))
    start = fit_stream_tubes(g, field, 0.9 * Q, max_nfev=1, **kw)
    assert start.result.nfev == 1 and fit.result.cost < start.result.cost


def test_a_shaped_fan_s_interval_maps_its_own_covariance_onto_the_fan():
    """edge_interval of a shaped fan takes the covariance of the shape's parameters,
    C_a = s^2 (E^T J^T J E)^+ with E the expansion, and maps it onto the fan's, E C_a E^T
    (with s^2 over m - n_a degrees of freedom). At full degree (K - 1) E is square and
    invertible, so the fan's own interval at the same fit comes back, to 1e-8 of its width;
    at degree 1 the 16 shape parameters are fewer than the fan's 40, and its interval
    differs."""
    import dataclasses

    from analysis.inverse.fan_shape import shape_expansion

    g, Q, offsets, _, _ = CASES["planar-concentric"]
    fit = fit_stream_tubes(g, _field(g, Q, offsets), 0.9 * Q, n_tubes=4, flux_share=0.9)
    n = len(fit.result.x)
    free = fit.edge_interval()
    for degree, same in ((len(Z) - 1, True), (1, False)):
        E = shape_expansion(fit.z_m, n, degree)
        assert E.shape == (n, (degree + 1) * n // len(Z))
        iv = dataclasses.replace(fit, expansion=E).edge_interval()
        width = free.hi_m["right"] - free.lo_m["right"]
        close = np.allclose(iv.hi_m["right"], free.hi_m["right"], rtol=0, atol=1e-8 * width.max())
        assert close == same, degree


@pytest.mark.parametrize("degree", [8, -1, 1.5, True])
def test_a_shaped_fan_s_degree_is_checked(degree):
    """A degree outside 0 to levels - 1, or not a whole number, is named in one line."""
    g, Q, offsets, _, _ = CASES["planar-concentric"]
    with pytest.raises(ValueError, match="degree: expected an integer from 0 to 7"):
        fit_stream_tubes(g, _field(g, Q, offsets), 0.9 * Q, n_tubes=4, degree=degree)
