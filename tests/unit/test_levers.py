"""The physics levers of issue 11 against analytic answers: front/back-wall friction
(Coulomb against the plane) and the polygons' area."""

import math

import numpy as np
import pymunk
import pytest

from dem.space import add_front_back_friction, add_particles, new_space, particle_areas
from silo_io.scenario_toml import builtin_text, parse_scenario


def _material(**kw):
    from silo.calibration import apply_overrides

    return parse_scenario(
        apply_overrides(builtin_text("tiny"), [(f"material.{k}", v) for k, v in kw.items()])
    )


def _one_particle(mu_fb: float, v0=(0.0, 0.0)):
    scen = _material(front_back_friction=mu_fb)
    space = new_space(scen, 1)
    body = add_particles(space, scen.material, np.array([[0.2, 1.0]]), np.array([0.005]))[0]
    add_front_back_friction(space, scen.material, [body])
    body.velocity = v0
    return space, body


@pytest.mark.parametrize("mu_fb", [0.1, 0.3, 0.6])
def test_front_back_friction_slows_a_falling_particle_to_g_times_one_minus_mu(mu_fb):
    """Falling from rest, friction against the plane opposes the motion with mu_fb m g:
    v(t) = g (1 - mu_fb) t (analytic; the impulse solver within 1 %)."""
    space, body = _one_particle(mu_fb)
    for _ in range(200):
        space.step(1e-3)
    assert -body.velocity.y == pytest.approx(9.81 * (1 - mu_fb) * 0.2, rel=0.01)
    assert abs(body.velocity.x) < 1e-9


def test_front_back_friction_holds_a_particle_whose_weight_is_below_the_limit():
    """Static friction: mu_fb >= 1 carries the whole weight, the particle does not move."""
    space, body = _one_particle(1.0)
    for _ in range(200):
        space.step(1e-3)
    assert abs(body.velocity.y) < 1e-6 and abs(body.position.y - 1.0) < 1e-6


def test_front_back_friction_decelerates_sliding_at_its_share_of_mu_g():
    """Sliding sideways while falling, the friction force mu_fb m g points against the
    velocity vector: the speed drops by at most mu_fb g t and the horizontal speed falls."""
    mu_fb, t = 0.3, 0.1
    space, body = _one_particle(mu_fb, v0=(2.0, 0.0))
    for _ in range(int(t / 1e-3)):
        space.step(1e-3)
    vx, vz = body.velocity
    # the horizontal deceleration is mu g times the share of the velocity that is horizontal
    assert 0 < 2.0 - vx < mu_fb * 9.81 * t * 1.01
    # the friction work: |v| below the frictionless |v| by at least (mu g t) x (vx/|v|) ~ 0.9
    free = math.hypot(2.0, 9.81 * t)
    assert math.hypot(vx, vz) < free - 0.8 * mu_fb * 9.81 * t


def test_no_front_back_friction_adds_no_constraint():
    scen = _material()
    space = new_space(scen, 1)
    body = add_particles(space, scen.material, np.array([[0.2, 1.0]]), np.array([0.005]))[0]
    add_front_back_friction(space, scen.material, [body])
    assert len(space.constraints) == 0


@pytest.mark.parametrize("sides", [3, 5, 6, 8])
def test_polygon_area_matches_pymunk_and_the_count_uses_it(sides):
    """A regular n-gon of circumradius R has area (n/2) R^2 sin(2 pi / n); the fill's particle
    count divides by it (a polygon fill is not 17-30 % short of its height)."""
    scen = _material(shape="polygon", polygon_sides=sides)
    m = scen.material
    r = np.array([0.005])
    area = particle_areas(m, r)[0]
    body = add_particles(pymunk.Space(), m, np.array([[0.0, 0.0]]), r)[0]
    poly = next(iter(body.shapes))
    assert area == pytest.approx(poly.area, rel=1e-9)
    assert m.shape_area_factor == pytest.approx(area / (math.pi * 0.005**2), rel=1e-12)
    disk = _material()
    ratio = scen.filling.count_for(scen.geometry, m) / disk.filling.count_for(
        disk.geometry, disk.material
    )
    assert ratio == pytest.approx(1 / m.shape_area_factor, rel=0.01)


def test_front_back_friction_is_validated():
    from silo_io.scenario_toml import ScenarioError

    with pytest.raises(
        ScenarioError, match=r"\[material\]\.front_back_friction: expected a number in"
    ):
        _material(front_back_friction=1.5)


def _janssen_bed(length_m: float, mu_fb: float = 0.4):
    """A settled-looking square lattice, 5 columns x 20 rows of 10 mm disks."""
    from dem.space import FrontBackFriction

    scen = _material(
        front_back_friction=mu_fb,
        front_back_janssen_length_m=length_m,
        polydispersity=0.0,
        diameter_m=0.01,
    )
    xs, zs = np.meshgrid(0.005 + 0.01 * np.arange(5), 0.005 + 0.01 * np.arange(20))
    pos = np.column_stack([xs.ravel(), zs.ravel()])
    radii = np.full(len(pos), 0.005)
    space = new_space(scen, len(pos))
    bodies = add_particles(space, scen.material, pos, radii)
    joints = add_front_back_friction(space, scen.material, bodies)
    fb = FrontBackFriction(scen.material, joints, np.array([b.mass for b in bodies]), radii, 0.05)
    return fb, pos, np.array([b.mass for b in bodies]), joints


def test_janssen_front_back_friction_follows_the_depth():
    """Limit = mu_fb m g (1 - exp(-h / lambda)) with h the depth below the bed's top (0.2 m):
    the analytic Janssen saturation, to 1e-12."""
    lam, mu_fb = 0.05, 0.4
    fb, pos, mass, joints = _janssen_bed(lam, mu_fb)
    particle = np.arange(len(pos))
    depth = fb.depths_m(particle, pos[:, 0], pos[:, 1])
    np.testing.assert_allclose(depth, 0.2 - pos[:, 1], atol=1e-12)
    fb.update(particle, pos[:, 0], pos[:, 1])
    limits = np.array([j.max_force for j in joints])
    np.testing.assert_allclose(
        limits, mu_fb * mass * 9.81 * (1 - np.exp(-(0.2 - pos[:, 1]) / lam)), rtol=1e-12
    )
    assert limits[pos[:, 1] < 0.01].min() > 0.97 * mu_fb * mass[0] * 9.81  # deep: saturated
    assert limits[pos[:, 1] > 0.19].max() < 0.1 * mu_fb * mass[0] * 9.81  # top: nearly free


def test_janssen_length_zero_keeps_the_weight_limit_and_a_crater_deepens_its_walls():
    """lambda = 0: update leaves mu_fb m g; the local surface follows a crater (a column whose
    top is lower than its neighbours' counts the neighbours' top)."""
    fb, pos, mass, joints = _janssen_bed(0.0)
    fb.update(np.arange(len(pos)), pos[:, 0], pos[:, 1])
    np.testing.assert_allclose([j.max_force for j in joints], 0.4 * mass * 9.81, rtol=1e-12)
    fb, pos, mass, joints = _janssen_bed(0.05)
    keep = ~((pos[:, 0] > 0.04) & (pos[:, 1] > 0.1))  # the last column half empty
    particle = np.nonzero(keep)[0]
    depth = fb.depths_m(particle, pos[keep, 0], pos[keep, 1])
    np.testing.assert_allclose(depth, 0.2 - pos[keep, 1], atol=1e-12)


def test_janssen_length_is_validated_and_reaches_the_run():
    from silo_io.scenario_toml import ScenarioError

    with pytest.raises(ScenarioError, match=r"front_back_janssen_length_m: expected"):
        _material(front_back_janssen_length_m=-0.1)
    assert _material(front_back_janssen_length_m=0.1).material.front_back_janssen_length_m == 0.1


def _hanging_pair(bond_number: float, under_wall: bool = False):
    """A particle hanging under a pinned one (or under a static ceiling), just touching."""
    import pymunk.batch as pb

    from dem.cohesion import Cohesion

    scen = _material(cohesion_bond_number=bond_number, polydispersity=0.0)
    m = scen.material
    r = m.diameter_m / 2
    space = new_space(scen, 2)
    overlap = 0.01 * r
    if under_wall:
        top = pymunk.Segment(space.static_body, (0.1, 1.0 + r), (0.3, 1.0 + r), 0.0)
        space.add(top)
        bodies = add_particles(space, m, np.array([[0.2, 1.0 - overlap]]), np.array([r]))
    else:
        bodies = add_particles(
            space, m, np.array([[0.2, 1.0], [0.2, 1.0 - 2 * r + overlap]]), np.array([r, r])
        )
        space.add(pymunk.PivotJoint(space.static_body, bodies[0], (0.2, 1.0)))
    ids = np.array([b.id for b in bodies], dtype=np.uint64)

    def particle_of_id(query):
        found = [int(np.nonzero(ids == q)[0][0]) if q in ids else -1 for q in query]
        return np.array(found, dtype=np.int64)

    buf = pb.Buffer()
    cohesion = Cohesion(m, space)
    for _ in range(500):
        buf.clear()
        pb.get_space_bodies(space, pb.BodyFields.BODY_ID, buf)
        native = particle_of_id(np.frombuffer(buf.int_buf(), dtype=np.uintp).astype(np.uint64))
        cohesion.apply(particle_of_id, native, np.ones(len(bodies), bool))
        space.step(1e-3)
    return bodies[-1], r, cohesion


@pytest.mark.parametrize(("bond_number", "holds"), [(1.5, True), (0.5, False), (0.0, False)])
def test_cohesion_holds_a_hanging_particle_when_the_bond_number_exceeds_one(bond_number, holds):
    """Two equal particles in contact attract with Bo m g (dem.cohesion): the lower one
    hangs from a pinned one for Bo > 1 and falls for Bo < 1 (force balance, 0.5 s)."""
    body, r, cohesion = _hanging_pair(bond_number)
    drop = (1.0 - 2 * r) - body.position.y
    if holds:
        assert abs(drop) < 0.05 * r and cohesion.contacts == 1
    else:
        # free fall from the moment the contact breaks: g t^2 / 2 over most of the 0.5 s
        assert drop > 0.5 * 9.81 * 0.4**2


def test_walls_are_not_cohesive():
    """A particle touching a static ceiling falls even at Bo = 5: walls do not attract."""
    body, r, cohesion = _hanging_pair(5.0, under_wall=True)
    assert 1.0 - body.position.y > 0.5 * 9.81 * 0.4**2 and cohesion.contacts == 0


def test_cohesion_bond_number_is_validated():
    from silo_io.scenario_toml import ScenarioError

    with pytest.raises(
        ScenarioError, match=r"cohesion_bond_number: expected a number in \[0.0, 50.0\]"
    ):
        _material(cohesion_bond_number=-1.0)
