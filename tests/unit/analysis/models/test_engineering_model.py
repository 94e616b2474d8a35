"""The engineering model (Zhang 1997, 5.2-5.4): trajectories, the falling surface, the top flow
layer and a varying discharge rate (issue 4, items 2-3).

Sources of the expected values: the semi-infinite kinematic solutions, along whose paths
``s = s0 sqrt(z/z0)`` the speed's Gaussian factor is constant, so the residence time is
T = (2/3) z0 / w(s0, z0) (planar) and T = z0 / (2 w(s0, z0)) (axisymmetric); the crater
volumes (5.1)-(5.2) and their planar forms (SPEC 4.4); conservation of discharged volume.
"""

import math

import numpy as np
import pytest

from analysis.core.geometry import AxisymmetricGeometry, HalfCylinderGeometry, PlanarGeometry
from analysis.models.discharge import Discharge
from analysis.models.engineering_model import Crater, predict
from analysis.models.kinematic import semi_infinite_velocity

B = 0.005
#: a bed so wide the walls do not matter within 1e-9 (images 50 m away, sqrt(2Bz) < 0.1 m)
WIDE = PlanarGeometry(100.0, 50.0)
ROUND = AxisymmetricGeometry(50.0)


@pytest.mark.parametrize(
    "geom,kind,factor", [(WIDE, "planar", 2 / 3), (ROUND, "axisymmetric", 0.5)]
)
def test_semi_infinite_residence_times(geom, kind, factor):
    """Integrated trajectories give T = (2/3) z/w (planar) and z/(2w) (axisymmetric) within
    1e-4 (solve_ivp rtol 1e-7; the start heights are far below the surface)."""
    q = 1e-3
    s0 = np.array([0.0, 0.02, 0.05, 0.08])
    z0 = np.array([0.5, 0.5, 0.8, 1.2])
    d = Discharge(q, 1e9)
    p = predict(
        geom,
        s0,
        z0,
        B_m=B,
        top_layer_m=0.0,
        fill_height_m=20.0,
        repose_deg=30.0,
        discharge=d,
        rtol=1e-7,
    )
    rate = q / geom.fraction if kind == "axisymmetric" else q
    _, w = semi_infinite_velocity(kind, s0, z0, rate, B)
    np.testing.assert_allclose(p.residence_s, factor * z0 / w, rtol=1e-4)
    assert not p.caught.any()
    # the path follows s = s0 sqrt(z/z0) (8.9)
    paths = predict(
        geom,
        s0[2:3],
        z0[2:3],
        B_m=B,
        top_layer_m=0.0,
        fill_height_m=20.0,
        repose_deg=30.0,
        discharge=d,
        rtol=1e-7,
        paths=True,
    ).paths[0]
    s, z = paths[:, 0], paths[:, 1]
    np.testing.assert_allclose(s, s0[2] * np.sqrt(z / z0[2]), atol=1e-6)


def test_crater_depth_cylinder_5_1_and_5_2():
    """(5.2) h_c = (3 V / (pi cot^2 beta))^(1/3) until the cone reaches the wall, then (5.1)
    h_c = (V + 2/3 pi R^3 tan beta) / (pi R^2); half cylinder: V doubled."""
    R, beta = 0.325, 34.0
    t = math.tan(math.radians(beta))
    c = Crater(HalfCylinderGeometry(R), beta, 0.87)
    V_wall = math.pi * R**3 * t / 3 / 2
    # the inverse is interpolated on 3001 depths: 1e-5 relative (1e-5 of 246 s in time)
    for V in (0.2 * V_wall, 0.9 * V_wall):
        assert c.depth(V) == pytest.approx((3 * 2 * V / (math.pi / t**2)) ** (1 / 3), rel=1e-5)
    for V in (1.5 * V_wall, 0.1):
        assert c.depth(V) == pytest.approx(
            (2 * V + 2 / 3 * math.pi * R**3 * t) / (math.pi * R**2), rel=1e-5
        )


def test_crater_depth_planar_central_outlet():
    """SPEC 4.4: h_c = sqrt(A tan beta) until the V meets the walls, then (A + W^2 tan beta/4)/W."""
    W, beta = 0.65, 30.0
    t = math.tan(math.radians(beta))
    c = Crater(PlanarGeometry(W, W / 2), beta, 0.9)
    A_wall = (W / 2) ** 2 * t
    assert c.depth(0.5 * A_wall) == pytest.approx(math.sqrt(0.5 * A_wall * t), rel=1e-5)
    assert c.depth(2 * A_wall) == pytest.approx((2 * A_wall + W**2 * t / 4) / W, rel=1e-5)


def test_top_layer_catches_and_rolls_to_the_axis():
    """A particle near the wall high in the bed is caught by the top flow layer and then leaves
    sooner than one lower down that waits for the kinematic field (the 'peak' of 6.3)."""
    g = HalfCylinderGeometry(0.325, 0.065)
    d = Discharge(4.97e-4, 246.0)
    p = predict(
        g,
        [0.3, 0.3, 0.0],
        [0.8, 0.3, 0.8],
        B_m=0.0066,
        top_layer_m=0.1,
        fill_height_m=0.87,
        repose_deg=34.0,
        discharge=d,
    )
    assert list(p.caught) == [True, True, True]
    assert p.residence_s[0] < p.residence_s[1]
    # the centre-line particle (caught at once: it is within h_t of the apex) leaves on the axis
    assert p.caught_at_s[2] == 0.0
    # no top layer: the same wall particle is caught only when the surface itself reaches it
    p0 = predict(
        g,
        [0.3],
        [0.8],
        B_m=0.0066,
        top_layer_m=0.0,
        fill_height_m=0.87,
        repose_deg=34.0,
        discharge=d,
    )
    assert p0.caught_at_s[0] > p.caught_at_s[0]


def test_varying_rate_maps_time_through_discharged_volume():
    """Only the field's magnitude follows q(t), so a particle leaves when the same volume has
    left: int_0^T q dt = q0 T0 (5.11)."""
    g = PlanarGeometry(0.65, 0.325, 0.03)
    q0, T = 2e-3, 400.0
    kw = dict(B_m=0.005, top_layer_m=0.05, fill_height_m=0.8, repose_deg=30.0)
    s0, z0 = np.array([0.0, 0.05, 0.15, -0.25]), np.array([0.3, 0.5, 0.6, 0.7])
    const = predict(g, s0, z0, discharge=Discharge(q0, T), **kw)

    def q(t):
        return q0 * (1 + t / T)  # V(t) = q0 (t + t^2 / 2T)

    var = predict(g, s0, z0, discharge=Discharge(q, T), **kw)
    V = q0 * const.residence_s
    expect = T * (-1 + np.sqrt(1 + 2 * V / (q0 * T)))
    ok = np.isfinite(expect) & (expect < T)
    np.testing.assert_allclose(var.residence_s[ok], expect[ok], rtol=1e-4)


def test_eccentric_planar_outlet():
    """Eccentric outlet: the particle straight above the outlet leaves first; and the model
    is mirror-symmetric: an outlet 0.1 m from the left wall and one 0.1 m from the right wall
    give the same times at mirrored offsets (to the solver's 1e-6)."""
    left, right = PlanarGeometry(0.65, 0.1, 0.05), PlanarGeometry(0.65, 0.55, 0.05)
    d = Discharge(1.5e-3, 300.0)
    s = np.array([0.0, -0.08, 0.08, 0.3, 0.5])
    z = np.array([0.4, 0.4, 0.4, 0.6, 0.75])
    kw = dict(
        B_m=0.006, top_layer_m=0.05, fill_height_m=0.8, repose_deg=32.0, discharge=d, rtol=1e-8
    )
    p, m = predict(left, s, z, **kw), predict(right, -s, z, **kw)
    assert p.residence_s[0] < np.nanmin(p.residence_s[1:])
    np.testing.assert_allclose(p.residence_s, m.residence_s, rtol=1e-6)
    np.testing.assert_array_equal(p.caught, m.caught)


def test_bad_start_height():
    with pytest.raises(ValueError, match="z0_m: expected start heights inside the fill"):
        predict(
            HalfCylinderGeometry(0.325),
            [0.1],
            [0.9],
            B_m=0.0066,
            top_layer_m=0.1,
            fill_height_m=0.87,
            repose_deg=34.0,
            discharge=Discharge(4.97e-4, 246.0),
        )


def test_discharge_from_record_recovers_a_cubic_rate_and_stays_non_negative():
    """Discharge.from_record: a record whose volume is a quartic (rate cubic, the form of
    (6.4)) is recovered to 1e-5 of its peak rate (measured 2.3e-6: the trapezoid record's
    own error); a staircase record (exits of parcels) gives a rate >= 0 everywhere, within 2 %
    of the true rate (measured 0.8 %) and of the volume discharged (measured 0.1 %)."""
    from scipy.integrate import cumulative_trapezoid

    t = np.linspace(0.0, 150.0, 301)
    q = 0.077 - 0.003 * t / 15 + 0.0012 * (t / 15) ** 2 + 0.00005 * (t / 15) ** 3
    V = cumulative_trapezoid(q, t, initial=0.0)
    d = Discharge.from_record(t, V, 150.0)
    np.testing.assert_allclose(d.rate_at(t), q, rtol=0, atol=1e-5 * q.max())
    stairs = np.floor(V / 0.05) * 0.05  # exits of 0.05 m^2 parcels
    d2 = Discharge.from_record(t, stairs, 150.0)
    assert np.all(d2.rate_at(np.linspace(0, 150, 1001)) >= 0)
    assert d2.volume_end == pytest.approx(V[-1], rel=0.02)
    np.testing.assert_allclose(d2.rate_at(t), q, rtol=0, atol=0.02 * q.max())
    with pytest.raises(ValueError, match="discharge record: expected at least 4 samples"):
        Discharge.from_record([0.0, 1.0], [0.0, 1.0], 1.0)


def test_paths_shared_between_top_layers_give_the_same_times():
    """The kinematic paths depend on B alone, so predictions at one B and several h_t share one
    path solve (engineering_model._shared_paths); each must equal a prediction made with
    nothing shared (bit for bit), and a different B must not reuse them."""
    from analysis.models import engineering_model as em

    g = HalfCylinderGeometry(0.325, 0.065)
    kw = dict(fill_height_m=0.87, repose_deg=34.0, discharge=Discharge(4.97e-4, 246.0))
    s0, z0 = np.array([0.0, 0.06, 0.18, 0.3]), np.array([0.3, 0.5, 0.7, 0.8])
    em._PATHS.clear()
    shared = [predict(g, s0, z0, B_m=0.0066, top_layer_m=h, **kw) for h in (0.0, 0.05, 0.1)]
    assert len(em._PATHS) == 1  # one solve for the three
    for h, p in zip((0.0, 0.05, 0.1), shared):
        em._PATHS.clear()
        alone = predict(g, s0, z0, B_m=0.0066, top_layer_m=h, **kw)
        np.testing.assert_array_equal(p.residence_s, alone.residence_s)
        np.testing.assert_array_equal(p.caught, alone.caught)
    other = predict(g, s0, z0, B_m=0.0132, top_layer_m=0.1, **kw)
    assert len(em._PATHS) == 2 and not np.allclose(other.residence_s, shared[2].residence_s)


@pytest.mark.parametrize("surface", [True, False])
def test_top_layers_predicted_together_equal_each_alone(surface):
    """predict_top_layers (a fit's scan: several h_t at one B, one root search for all their
    captures) gives, for each h_t, predict's prediction bit for bit: times, captures and
    paths; with some particles caught under one layer and not another, repeated start points
    and, with ``surface`` False, none caught at all."""
    from analysis.models import engineering_model as em

    g = HalfCylinderGeometry(0.325, 0.065)
    kw = dict(B_m=0.0066, fill_height_m=0.87, repose_deg=34.0, surface=surface, paths=True)
    kw |= dict(discharge=Discharge(lambda t: 4.97e-4 * (1 + t / 500), 246.0))
    s0 = np.array([0.0, 0.06, 0.18, 0.3, 0.3, 0.12, 0.06])
    z0 = np.array([0.3, 0.5, 0.7, 0.8, 0.3, 0.85, 0.5])
    layers = (0.0, 0.02, 0.1, 0.3)
    together = em.predict_top_layers(g, s0, z0, top_layers_m=layers, **kw)
    caught = [p.caught.sum() for p in together]
    assert (caught == [0] * 4) if not surface else (len(set(caught)) > 1)
    for h, p in zip(layers, together, strict=True):
        alone = predict(g, s0, z0, top_layer_m=h, **kw)
        for name in ("residence_s", "caught", "caught_at_s", "exit_volume"):
            np.testing.assert_array_equal(getattr(p, name), getattr(alone, name))
        for a, b in zip(p.paths, alone.paths, strict=True):
            np.testing.assert_array_equal(a, b)


def _descent_one(axis, z_start, V_start):
    """The descent along the axis of one particle, step by step (the rule of
    engineering_model._AxisDescent, as it was written particle by particle)."""
    z_start = min(z_start, axis.H - float(axis.crater.depth(V_start)))
    if z_start <= axis.eps:
        return V_start
    F0 = float(np.interp(z_start, axis.z, axis.F))
    V_free = V_start + F0
    j = np.searchsorted(axis.V, V_start)
    V = axis.V[j:]
    z_free = np.interp(F0 - (V - V_start), axis.F, axis.z, left=0.0)
    meet = np.nonzero((axis.apex[j:] <= z_free) & (V_free > V))[0]
    if len(meet) == 0:
        return V_free if V_free <= axis.V_limit else math.inf
    k = j + meet[0]  # the apex overtakes it: ride the apex until the axis outruns it
    w_at_apex = np.interp(np.maximum(axis.apex[k:], axis.eps), axis.z, axis.w0)
    leave = np.nonzero(w_at_apex >= axis.apex_speed[k:])[0]
    if len(leave) == 0:
        return math.inf
    m = k + leave[0]
    V_exit = axis.V[m] + float(np.interp(max(axis.apex[m], axis.eps), axis.z, axis.F))
    return V_exit if V_exit <= axis.V_limit else math.inf


@pytest.mark.parametrize(
    "geometry,emptied",
    [(HalfCylinderGeometry(0.325, 0.065), 0.14), (PlanarGeometry(0.4, 0.2), 0.6)],
)
def test_axis_descents_at_once_equal_each_particle_s(geometry, emptied):
    """The descents of caught particles along the axis, all at once, equal the rule applied
    particle by particle, bit for bit: at the outlet already, free to the outlet, overtaken
    by the apex and riding it, and not out by the end of discharge (each case present)."""
    from analysis.models import engineering_model as em

    H, eps = 0.87, 0.87e-6
    V_end = emptied * geometry.plan_area_m2() * H  # the share emptied when discharge stops
    axis = em._axis_descent(geometry, (0.0066, 1e-6, math.inf), 34.0, H, eps, V_end)
    rng = np.random.default_rng(5)
    z = np.concatenate([rng.uniform(0.0, H, 3000), [eps / 2, 0.5 * H, H]])
    V = np.concatenate([rng.uniform(0.0, 1.0, 3000), [0.1, 0.999, 0.5]]) * V_end
    got = axis.exit_volumes(z, V)
    want = np.array([_descent_one(axis, a, b) for a, b in zip(z, V)])
    np.testing.assert_array_equal(got, want)
    free = V + np.interp(np.minimum(z, H - axis.crater.depth(V)), axis.z, axis.F)
    rode = np.isfinite(want) & (want != V) & (want != free)
    assert (want == V).any() and np.isinf(want).any() and rode.any() and (want == free).any()


@pytest.mark.parametrize("span", [(0.0, 5.0), (1.0, 0.01)])
def test_stacked_dense_output_equals_scipy_s(span):
    """The captures' vectorised dense output (dense_output.StackedDense) is scipy's
    RK45 interpolant (``OdeSolution``) with the segments stacked: the same values to round-off
    (4 ulp of O(1) states) for every state, for one state per point, and at the solver's own
    steps, integrating forwards and backwards (the paths run from sigma = 1 down)."""
    from scipy.integrate import solve_ivp

    from analysis.models.dense_output import StackedDense

    def rhs(t, y):
        return np.array([-y[0] * t, np.sin(t * y[1]), y[0] - y[1]])

    sol = solve_ivp(rhs, span, [1.0, 2.0, 3.0], dense_output=True, rtol=1e-6)
    dense = StackedDense(sol.sol)
    x = np.linspace(min(span), max(span), 997)
    rows = np.arange(len(x)) % 3
    expected = sol.sol(x)
    np.testing.assert_allclose(dense(x), expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(dense.at(x, rows), expected[rows, np.arange(len(x))], atol=1e-15)
    np.testing.assert_allclose(dense(sol.t), sol.y, rtol=0, atol=1e-15)
