"""Contact cohesion between particles: a constant attraction along the normal of every
particle-particle contact (issue 11, the lever for stagnant zones steeper than the heap).

Model
-----
Every pair of particles in contact (an active pymunk arbiter between two dynamic bodies)
attracts with a force of magnitude ``F_c = Bo * m_mean * g`` along the contact normal, where
``Bo`` is the granular Bond number (``material.cohesion_bond_number``) and ``m_mean`` the mean
particle mass per unit depth [kg/m]. It is the zero-range ("contact") cohesion of Rognon et
al. (2008, J. Fluid Mech. 596, 21-47) and of Mandal et al. (2020, Phys. Rev. Fluids 5,
034303) reduced to its simplest form: the force is on while the contact lasts and gone
when the particles part, so it adds tensile strength ``~ F_c / d`` to the bed without a
cohesive range. A pair of equal particles holds each other against gravity when
``Bo > 1`` (tested: a particle hangs from a pinned one at ``Bo = 1.5`` and falls at 0.5).
Walls are not cohesive: the stagnant zones the lever is for form against the moving solid,
not against the wall (and wall adhesion would hide them).

The thesis's polypropylene pellets are dry and not cohesive (§3.3.1). In this planar model
cohesion stands in for what holds the thesis's stagnant zones at a steep angle in a half
cylinder (the hoop stresses a planar bed lacks); it is a calibration lever, documented as
such in ``docs/calibration.md``, not a claim about the pellets.

Cost: one batched read of the space's arbiters and one batched write of the forces per step
(``pymunk.batch``), vectorised with numpy; measured in ``docs/calibration.md`` (run 12).
Forces set on a body last one step (pymunk clears them after each step), so
:meth:`Cohesion.apply` runs before every step.
"""

from __future__ import annotations

import numpy as np
import pymunk
import pymunk.batch as pb

from silo_io.scenario import Material

GRAVITY_M_S2 = 9.81

_ARB = pb.ArbiterFields.BODY_A_ID | pb.ArbiterFields.BODY_B_ID | pb.ArbiterFields.NORMAL
_ARB = _ARB | pb.ArbiterFields.CONTACT_COUNT
_LAYOUT = pb.get_arbiter_layout(_ARB)
_FORCE = pb.BodyFields.FORCE
_INT_STRIDE, _FLOAT_STRIDE = _LAYOUT.int_stride, _LAYOUT.float_stride


def _column(field: pb.ArbiterFields, stride: int) -> int:
    """Where a field sits in a record (the layout's own packing, read once)."""
    return int(_LAYOUT.component(np.arange(stride), field)[0])


_A = _column(pb.ArbiterFields.BODY_A_ID, _INT_STRIDE)
_B = _column(pb.ArbiterFields.BODY_B_ID, _INT_STRIDE)
_COUNT = _column(pb.ArbiterFields.CONTACT_COUNT, _INT_STRIDE)
_NX = _column(pb.ArbiterFields.NORMAL, _FLOAT_STRIDE)


def contact_force_n(m: Material) -> float:
    """The cohesive force of one contact, ``F_c = Bo m_mean g``.

    Parameters
    ----------
    m : the scenario's material

    Returns
    -------
    float
        [N per m of depth]
    """
    return m.cohesion_bond_number * m.density_kg_m3 * m.mean_area_m2 * GRAVITY_M_S2


class Cohesion:
    """The cohesive forces of a space's particle-particle contacts, set before each step.

    Parameters
    ----------
    m : the material (``cohesion_bond_number`` > 0 switches it on)
    space : the pymunk space
    """

    def __init__(self, m: Material, space: pymunk.Space):
        self.force_n = contact_force_n(m)
        self.space = space
        self._arb = pb.Buffer()
        self._out = pb.Buffer()
        self.contacts = 0  #: cohesive contacts at the last :meth:`apply`

    @property
    def on(self) -> bool:
        return self.force_n > 0

    def apply(self, particle_of_id, record_particle: np.ndarray, alive: np.ndarray) -> None:
        """Set every body's force from the contacts of the last step.

        Parameters
        ----------
        particle_of_id : callable mapping pymunk body ids (uint64 array) to particle
            indices, -1 for a body that is not a particle (the static body)
        record_particle : (R,) particle index of each record in pymunk's native body
            order, -1 for the static body (``_Bodies.read``)
        alive : (N,) particles still in the space
        """
        if not self.on:
            return
        self._arb.clear()
        pb.get_space_arbiters(self.space, _ARB, self._arb)
        ints = np.frombuffer(self._arb.int_buf(), dtype=np.uintp).reshape(-1, _INT_STRIDE)
        floats = np.frombuffer(self._arb.float_buf(), dtype=np.float64)
        floats = floats.reshape(-1, _FLOAT_STRIDE)
        touching = ints[:, _COUNT] > 0
        normals = floats[touching][:, _NX : _NX + 2]
        ab = particle_of_id(ints[touching][:, [_A, _B]].astype(np.uint64).ravel())
        a, b = ab[0::2], ab[1::2]
        n = len(alive)
        ok = (a >= 0) & (b >= 0)
        ok[ok] &= alive[a[ok]] & alive[b[ok]]
        a, b = a[ok], b[ok]
        nx, nz = normals[ok, 0], normals[ok, 1]
        # pymunk lists its arbiters in hash-set order (shape addresses), which differs from
        # process to process: sum in the pairs' order instead, so a run is deterministic
        order = np.lexsort((b, a))
        a, b, nx, nz = a[order], b[order], nx[order], nz[order]
        self.contacts = len(a)
        # the normal points from A to B: A is pulled along it, B against it
        fx = self.force_n * (np.bincount(a, nx, n) - np.bincount(b, nx, n))
        fz = self.force_n * (np.bincount(a, nz, n) - np.bincount(b, nz, n))
        live = record_particle >= 0
        out = np.zeros((len(record_particle), 2))
        out[live, 0] = fx[record_particle[live]]
        out[live, 1] = fz[record_particle[live]]
        self._out.clear()
        self._out.set_float_buf(np.ascontiguousarray(out.ravel()))
        pb.set_space_bodies(self.space, _FORCE, self._out)
