"""The dynamic bodies of a run as numpy arrays: one ``pymunk.batch`` read a step gives every
body's id, position, velocity and spin, and a cached map takes pymunk's native body order
(which a removal reorders) to the particle index the run uses (a Python loop over bodies
costs about twice a step, SPEC section 5).
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pymunk.batch as pb

from silo_io.scenario import Scenario

_FIELDS = (
    pb.BodyFields.BODY_ID
    | pb.BodyFields.POSITION
    | pb.BodyFields.VELOCITY
    | pb.BodyFields.ANGULAR_VELOCITY
)
_SPIN = pb.BodyFields.ANGULAR_VELOCITY


class Bodies:
    """The dynamic bodies and a cached map from pymunk's native body order to particle index.

    Parameters
    ----------
    space : the run's space
    bodies : the particles' bodies already in it, in particle order
    """

    def __init__(self, space: pymunk.Space, bodies: list[pymunk.Body]):
        self.space = space
        self.bodies: list[pymunk.Body] = []
        self._ids = np.empty(0, dtype=np.uint64)
        self._buf = pb.Buffer()
        self._spin_buf = pb.Buffer()
        self._index: np.ndarray | None = None
        self.alive = np.empty(0, bool)
        self.extend(bodies)

    def extend(self, bodies: list[pymunk.Body]) -> None:
        """Track bodies just added to the space (particle indices continue in order).

        Parameters
        ----------
        bodies : the new bodies, in particle order
        """
        self.bodies.extend(bodies)
        self._ids = np.concatenate([self._ids, np.array([b.id for b in bodies], dtype=np.uint64)])
        self._order = np.argsort(self._ids)
        self._sorted = self._ids[self._order]
        self.alive = np.concatenate([self.alive, np.ones(len(bodies), bool)])
        self._index = None

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """Every body's record, one batch read.

        Returns
        -------
        index : (n,) particle index per record, -1 for the static body
        rec : (n, 5) records x, z [m], vx, vz [m/s], w [rad/s]
        """
        self._buf.clear()
        pb.get_space_bodies(self.space, _FIELDS, self._buf)
        rec = np.frombuffer(self._buf.float_buf(), dtype=np.float64).reshape(-1, 5)
        if self._index is None or len(self._index) != len(rec):
            ids = np.frombuffer(self._buf.int_buf(), dtype=np.uintp).astype(np.uint64)
            self._index = self.particles_of(ids)
        return self._index, rec

    def particles_of(self, ids: np.ndarray) -> np.ndarray:
        """Particle index of each pymunk body id.

        Parameters
        ----------
        ids : pymunk body ids (uint64)

        Returns
        -------
        numpy.ndarray
            each id's particle index, -1 for a body that is not one
        """
        if len(self._sorted) == 0:
            return np.full(len(ids), -1, dtype=np.int64)
        pos = np.clip(np.searchsorted(self._sorted, ids), 0, len(self._sorted) - 1)
        return np.where(self._sorted[pos] == ids, self._order[pos], -1)

    def set_spin(self, omega: np.ndarray) -> None:
        """Set every body's spin, in the order :meth:`read` gives.

        Parameters
        ----------
        omega : (n,) angular velocities [rad/s]
        """
        self._spin_buf.set_float_buf(np.ascontiguousarray(omega, dtype=np.float64))
        pb.set_space_bodies(self.space, _SPIN, self._spin_buf)

    def remove(self, particles: np.ndarray) -> None:
        """Take particles out of the space (their shapes and constraints with them).

        Parameters
        ----------
        particles : their particle indices
        """
        for i in particles.tolist():
            b = self.bodies[i]
            self.space.remove(b, *b.shapes, *b.constraints)
            self.alive[i] = False
        self._index = None  # removal reorders the native body array


def damp_spin(scenario: Scenario, handle: Bodies, rec: np.ndarray) -> None:
    """Angular damping, ``omega <- omega exp(-c dt)`` on every body, vectorised.

    Parameters
    ----------
    scenario : the run's scenario (``material.angular_damping_per_s`` c [1/s], the time step)
    handle : the bodies
    rec : their records from :meth:`Bodies.read` (spin in column 4 [rad/s])
    """
    c = scenario.material.angular_damping_per_s
    if c > 0:
        handle.set_spin(rec[:, 4] * math.exp(-c * scenario.numerics.time_step_s))
