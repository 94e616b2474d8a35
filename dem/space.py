"""Building the pymunk space: walls, floor, gate, hopper and particles.

Measured choices (``docs/performance.md``): the spatial hash (cell = largest diameter)
instead of the default bounding-box tree, the AVX2 solver (``SolverMode.AUTO``), a
collision slop of 1 % of a diameter (pymunk's default 0.1 length units is ten diameters
in metres), and a space rebuilt from the settled positions before the discharge (a space
that has run since the fill steps markedly slower).

Pymunk combines two shapes' friction and elasticity by multiplying them, so each particle
shape carries ``sqrt(mu)`` and ``sqrt(e)``, and each wall ``mu_wall / sqrt(mu)``, ``sqrt(e)``:
particle-particle contacts then get the scenario's ``friction`` and ``restitution``, and
particle-wall contacts its ``wall_friction``.

Walls are segments whose inner faces lie exactly on ``x = 0``, ``x = width`` and ``z = 0``
(the segment centre lines sit half a wall thickness outside).
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from silo_io.scenario import Geometry, Material, Scenario

#: Rounding radius of the wall segments [m] (pymunk segments are capsules).
WALL_RADIUS_FACTOR = 0.25  # of the mean particle diameter


def new_space(scenario: Scenario, n_particles: int) -> pymunk.Space:
    """A pymunk space set up for a scenario (gravity, solver iterations, collision slop, spatial
    hash sized to the particles).

    Parameters
    ----------
    scenario : the scenario
    n_particles : the particles it will hold

    Returns
    -------
    pymunk.Space
    """
    s = pymunk.Space()
    s.gravity = (0.0, -9.81)
    s.iterations = scenario.numerics.solver_iterations
    s.collision_slop = scenario.slop_m
    s.use_spatial_hash(scenario.material.max_diameter_m, max(1000, 2 * n_particles))
    s.solver_mode = pymunk.SolverMode.AUTO
    return s


def wall_segments(
    g: Geometry, top_m: float
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Inner faces of the walls, floor (both sides of the outlet) and hopper, as segments.

    Parameters
    ----------
    g : the scenario's geometry
    top_m : the walls' height [m]

    Returns
    -------
    list
        ``((x0, z0), (x1, z1))`` segments [m]
    """
    segs = [((0.0, 0.0), (0.0, top_m)), ((g.width_m, 0.0), (g.width_m, top_m))]
    if g.outlet_left_m > 0:
        segs.append(((0.0, 0.0), (g.outlet_left_m, 0.0)))
    if g.outlet_right_m < g.width_m:
        segs.append(((g.outlet_right_m, 0.0), (g.width_m, 0.0)))
    segs.extend(g.hopper_segments())
    return segs


def _offset_outward(seg, r: float, g: Geometry):
    """Shift a segment by ``r`` away from the solid so its capsule face lies on the line."""
    (x0, z0), (x1, z1) = seg
    dx, dz = x1 - x0, z1 - z0
    L = math.hypot(dx, dz)
    nx, nz = dz / L, -dx / L  # a unit normal
    # the solid is on the side of the silo's middle, above the floor
    mx, mz = g.width_m / 2 - (x0 + x1) / 2, g.height_m / 2 - (z0 + z1) / 2
    if nx * mx + nz * mz > 0:
        nx, nz = -nx, -nz
    return (x0 + nx * r, z0 + nz * r), (x1 + nx * r, z1 + nz * r)


def particle_coefficients(m: Material) -> tuple[float, float]:
    """The friction and elasticity of a particle shape; pymunk multiplies the pair's values.

    Parameters
    ----------
    m : the scenario's material

    Returns
    -------
    friction, elasticity : float
        [-]
    """
    return math.sqrt(m.friction), math.sqrt(m.restitution)


def wall_coefficients(m: Material) -> tuple[float, float]:
    """The friction and elasticity of a wall shape, so that particle x wall = the scenario's
    values.

    Parameters
    ----------
    m : the scenario's material

    Returns
    -------
    friction, elasticity : float
        [-]
    """
    f = m.wall_friction / math.sqrt(m.friction) if m.friction > 0 else 0.0
    return f, math.sqrt(m.restitution)


def add_walls(
    space: pymunk.Space, g: Geometry, m: Material, top_m: float, with_gate: bool
) -> pymunk.Segment | None:
    """Add the static walls.

    Parameters
    ----------
    space : the space
    g : the scenario's geometry
    m : the scenario's material
    top_m : the walls' height [m]
    with_gate : also close the outlet with a gate

    Returns
    -------
    pymunk.Segment or None
        the gate shape, if asked for
    """
    r = WALL_RADIUS_FACTOR * m.diameter_m
    for seg in wall_segments(g, top_m):
        a, b = _offset_outward(seg, r, g)
        sh = pymunk.Segment(space.static_body, a, b, r)
        sh.friction, sh.elasticity = wall_coefficients(m)
        space.add(sh)
    if not with_gate:
        return None
    gate = pymunk.Segment(
        space.static_body, (g.outlet_left_m - r, -r), (g.outlet_right_m + r, -r), r
    )
    gate.friction, gate.elasticity = wall_coefficients(m)
    space.add(gate)
    return gate


def particle_vertices(m: Material, radius: float, angle: float) -> list[tuple[float, float]]:
    """The vertices of a regular polygon particle, about its centre.

    Parameters
    ----------
    m : the scenario's material
    radius : the circumradius [m]
    angle : the orientation [rad]

    Returns
    -------
    list of tuple of float
        (x, y) [m]
    """
    n = m.polygon_sides
    return [
        (
            radius * math.cos(angle + 2 * math.pi * k / n),
            radius * math.sin(angle + 2 * math.pi * k / n),
        )
        for k in range(n)
    ]


def particle_areas(m: Material, radii: np.ndarray) -> np.ndarray:
    """Particle areas (disk, or regular polygon of circumradius ``radius``).

    Parameters
    ----------
    m : the scenario's material
    radii : the radii [m]

    Returns
    -------
    numpy.ndarray
        [m^2]
    """
    if m.shape == "disk":
        return np.pi * radii**2
    n = m.polygon_sides
    return 0.5 * n * radii**2 * math.sin(2 * math.pi / n)


def add_particles(
    space: pymunk.Space,
    m: Material,
    positions: np.ndarray,
    radii: np.ndarray,
    angles: np.ndarray | None = None,
) -> list[pymunk.Body]:
    """Add one dynamic body per particle, in index order.

    Parameters
    ----------
    space : the space
    m : the scenario's material
    positions : (n, 2) centres [m]
    radii : (n,) radii [m]
    angles : (n,) orientations [rad] (None: 0)

    Returns
    -------
    list of pymunk.Body
    """
    areas = particle_areas(m, radii)
    bodies = []
    for i in range(len(radii)):
        r = float(radii[i])
        mass = m.density_kg_m3 * float(areas[i])  # per unit depth [kg/m]
        if m.shape == "disk":
            body = pymunk.Body(mass, pymunk.moment_for_circle(mass, 0.0, r))
            shape = pymunk.Circle(body, r)
        else:
            verts = particle_vertices(m, r, 0.0)
            body = pymunk.Body(mass, pymunk.moment_for_poly(mass, verts))
            shape = pymunk.Poly(body, verts)
            if angles is not None:
                body.angle = float(angles[i])
        body.position = (float(positions[i, 0]), float(positions[i, 1]))
        shape.friction, shape.elasticity = particle_coefficients(m)
        space.add(body, shape)
        bodies.append(body)
    return bodies


def add_rolling_resistance(
    space: pymunk.Space, m: Material, bodies: list[pymunk.Body], radii: np.ndarray
) -> None:
    """Rolling resistance as a torque-limited motor (rate 0) between each particle and the static
    world, so it acts inside the contact solver.

    The torque limit is ``mu_r R m g``: a constant-torque ("type A") rolling resistance with
    the normal force taken as the particle's weight. Resisting spin after each step does not
    work in an impulse solver: the friction impulses of the next step rebuild the rolling
    (measured: heap angles unchanged). Contact forces in a heap exceed a particle's weight, so
    ``mu_r`` here is larger than a contact-force-based coefficient for the same heap; each
    scenario's value is calibrated against its target angle of repose (``docs/calibration.md``).

    Parameters
    ----------
    space : the space
    m : the scenario's material
    bodies : the particles' bodies
    radii : their radii [m]
    """
    if m.rolling_resistance <= 0:
        return
    for b, r in zip(bodies, radii.tolist()):
        motor = pymunk.SimpleMotor(b, space.static_body, 0.0)
        motor.max_force = m.rolling_resistance * r * b.mass * 9.81
        space.add(motor)


def add_front_back_friction(
    space: pymunk.Space, m: Material, bodies: list[pymunk.Body]
) -> list[pymunk.PivotJoint]:
    """Quasi-2-D friction against the silo's front and back walls.

    Model: each particle slides on the plane against a Coulomb force of at most ``mu_fb m g``
    (``mu_fb`` = ``front_back_friction``), the weight standing in for the normal force the
    front and back walls exert. It is the usual pymunk idiom for friction with a plane (the
    "tank" demo): a ``PivotJoint`` between the particle's centre and the static body with
    ``max_bias = 0`` (no position correction, so it only removes relative velocity) and
    ``max_force = mu_fb m g`` (``collide_bodies`` must stay true: the walls are shapes of the
    static body). Acting inside the solver, it stops a particle whose other forces are below
    the limit (static friction) and decelerates a free one at ``mu_fb g`` (tested). Rotation
    against the plane is left free. With a Janssen length the limit then follows the depth
    (:class:`FrontBackFriction`).

    Cost: one constraint per particle, about what the rolling-resistance motor costs
    (``docs/calibration.md``).

    Parameters
    ----------
    space : the space
    m : the scenario's material
    bodies : the particles' bodies

    Returns
    -------
    list of pymunk.PivotJoint
    """
    if m.front_back_friction <= 0:
        return []
    joints = []
    for b in bodies:
        joint = pymunk.PivotJoint(space.static_body, b, (0.0, 0.0), (0.0, 0.0))
        joint.max_bias = 0.0
        joint.max_force = m.front_back_friction * b.mass * 9.81
        space.add(joint)
        joints.append(joint)
    return joints


class FrontBackFriction:
    """The front/back-wall friction of :func:`add_front_back_friction` with a force limit
    that follows Janssen's pressure, updated as the bed moves.

    In a thin cell the walls' normal stress grows with the depth ``h`` below the free surface
    as Janssen's ``sigma(h) = sigma_inf (1 - exp(-h / lambda))`` (Janssen 1895; Sperl 2006),
    so near the surface the walls hold little and deep down a fixed share of the weight. The
    limit on particle ``i`` is ``mu_fb m_i g (1 - exp(-h_i / lambda))``, with ``mu_fb`` the
    deep share (``front_back_friction``) and ``lambda`` the Janssen length
    (``front_back_janssen_length_m``). ``h_i`` is the height of the local free surface (the
    highest particle top in a column two largest diameters wide, the particle's and its two
    neighbours') above the particle's centre. With ``lambda = 0`` the limit stays
    ``mu_fb m g`` and :meth:`update` does nothing.

    Parameters
    ----------
    m : the material
    joints : one joint per particle, in particle order (empty when the friction is off)
    masses_kg : particle masses per unit depth [kg/m]
    radii_m : circumradii [m]
    width_m : silo width [m]
    """

    def __init__(
        self,
        m: Material,
        joints: list[pymunk.PivotJoint],
        masses_kg: np.ndarray,
        radii_m: np.ndarray,
        width_m: float,
    ):
        self.joints = list(joints)
        self.length_m = m.front_back_janssen_length_m
        self.mu_fb = m.front_back_friction
        self.limit_n = m.front_back_friction * np.asarray(masses_kg, float) * 9.81
        self.radii_m = np.asarray(radii_m, float)
        self.column_m = 2 * m.max_diameter_m
        self.n_columns = max(1, int(math.ceil(width_m / self.column_m)))

    def extend(self, joints: list[pymunk.PivotJoint], masses_kg, radii_m) -> None:
        """Particles added to the space (a pour), in particle order.

        Parameters
        ----------
        joints : their front/back friction joints
        masses_kg : their masses [kg]
        radii_m : their radii [m]
        """
        if not joints:
            return
        self.joints += joints
        self.limit_n = np.concatenate(
            [self.limit_n, self.mu_fb * np.asarray(masses_kg, float) * 9.81]
        )
        self.radii_m = np.concatenate([self.radii_m, np.asarray(radii_m, float)])

    def depths_m(self, particle: np.ndarray, x_m: np.ndarray, z_m: np.ndarray) -> np.ndarray:
        """The depth below the local free surface of each listed particle.

        Parameters
        ----------
        particle : the particles' indices
        x_m, z_m : their positions [m]

        Returns
        -------
        numpy.ndarray
            [m]
        """
        col = np.clip((x_m / self.column_m).astype(int), 0, self.n_columns - 1)
        top = np.full(self.n_columns, -np.inf)
        np.maximum.at(top, col, z_m + self.radii_m[particle])
        # a column's surface: the highest top of it and its neighbours (fills single gaps)
        padded = np.concatenate([[-np.inf], top, [-np.inf]])
        surface = np.maximum(np.maximum(padded[:-2], padded[1:-1]), padded[2:])
        return np.maximum(surface[col] - z_m, 0.0)

    def update(self, particle: np.ndarray, x_m: np.ndarray, z_m: np.ndarray) -> None:
        """Set each listed particle's limit from its depth.

        Parameters
        ----------
        particle : the particles' indices
        x_m, z_m : their positions [m]
        """
        if self.length_m <= 0 or not self.joints or len(particle) == 0:
            return
        h = self.depths_m(particle, x_m, z_m)
        limits = self.limit_n[particle] * -np.expm1(-h / self.length_m)
        for i, f in zip(particle.tolist(), limits.tolist()):
            self.joints[i].max_force = f


def add_particle_constraints(
    space: pymunk.Space, m: Material, bodies: list[pymunk.Body], radii: np.ndarray
) -> list[pymunk.PivotJoint]:
    """Every per-particle constraint the material asks for (rolling resistance, front/back
    friction).

    Parameters
    ----------
    space : the space
    m : the scenario's material
    bodies : the particles' bodies
    radii : their radii [m]

    Returns
    -------
    list of pymunk.PivotJoint
        the front/back friction joints (for :class:`FrontBackFriction`)
    """
    add_rolling_resistance(space, m, bodies, radii)
    return add_front_back_friction(space, m, bodies)
