"""Dilation of the flowing solid (Zhang 1997, 3.9), for any geometry.

.. math::

    \\bar q = (V_{fill} - V_{dead}) / T_{tot}                      \\qquad (3.10)

    Q_{exit} = \\bar q\\, t                                          \\qquad (3.9)

    \\psi = (Q_{exit} - Q_{cone}) / Q_{flow}                         \\qquad (3.11)

    \\rho_{flow} = \\rho_b (1 - \\psi)                                \\qquad (3.12)

``Q_flow`` is the volume inside the FCB (``geometry.enclosed_volume``, Eq. (3.8)) and ``Q_cone``
the volume displaced below the initial surface (``geometry.displaced_volume``). The thesis's
Eq. (3.10) is the half-cylinder case, ``V_dead = (pi R^2 / 2)(2/3) R tan(beta)``: the solid below a
cone at the angle of repose rising from the outlet axis to the wall. Here ``V_dead`` is that cone
in any geometry (planar: a triangle against each wall, the outlet taken as a line, as in Eq. (3.10)).
Volumes are [m^3] (planar: [m^2] per unit depth), rates per second.
"""

from __future__ import annotations

from dataclasses import dataclass


def dead_zone_volume(geometry, repose_deg: float) -> float:
    """Solid left below a repose-angle surface rising from the outlet axis to the walls.

    Parameters
    ----------
    geometry : the silo (:class:`~analysis.core.geometry.Geometry`)
    repose_deg : the angle of repose [deg]

    Returns
    -------
    float
        the volume [m^3; planar m^2 per unit depth]
    """
    return geometry.heap_volume(repose_deg)


def fill_volume(geometry, fill_height_m: float) -> float:
    """Volume of a level fill.

    Parameters
    ----------
    geometry : the silo (:class:`~analysis.core.geometry.Geometry`)
    fill_height_m : the fill height [m]

    Returns
    -------
    float
        plan area times height [m^3; planar m^2 per unit depth]
    """
    return geometry.plan_area_m2() * fill_height_m


def mean_discharge_rate(
    geometry, fill_height_m: float, repose_deg: float, total_time_s: float
) -> float:
    """Eq. (3.10): the whole discharge's mean volumetric rate.

    Parameters
    ----------
    geometry : the silo (:class:`~analysis.core.geometry.Geometry`)
    fill_height_m : the fill height [m]
    repose_deg : the angle of repose of the dead zone left at the end [deg]
    total_time_s : the whole discharge's duration [s]

    Returns
    -------
    float
        (fill - dead zone) / time [m^3/s; planar m^2/s per unit depth]
    """
    return (
        fill_volume(geometry, fill_height_m) - dead_zone_volume(geometry, repose_deg)
    ) / total_time_s


def dilation(q_exit: float, q_cone: float, q_flow: float) -> float:
    """Eq. (3.11): expansive volume strain of the flowing solid.

    Parameters
    ----------
    q_exit : volume discharged, Eq. (3.9) [m^3; planar m^2]
    q_cone : volume displaced below the initial surface [m^3; planar m^2]
    q_flow : volume inside the FCB, Eq. (3.8) [m^3; planar m^2]; must be positive

    Returns
    -------
    float
        psi [-]
    """
    if q_flow <= 0:
        raise ValueError(f"q_flow: expected a positive volume inside the FCB, got {q_flow}")
    return (q_exit - q_cone) / q_flow


def flowing_bulk_density(bulk_density_kg_m3: float, psi: float) -> float:
    """Eq. (3.12): bulk density of the flowing solid.

    Parameters
    ----------
    bulk_density_kg_m3 : the bulk density at rest [kg/m^3]
    psi : the dilation, Eq. (3.11) [-]

    Returns
    -------
    float
        ``rho_b (1 - psi)`` [kg/m^3]
    """
    return bulk_density_kg_m3 * (1 - psi)


def dilation_from_profiles(
    geometry,
    q_exit_m3: float,
    fcb_z_m,
    fcb_m,
    surface_s_m,
    surface_z_m,
    initial_surface_z_m: float,
    fcb_right_m=None,
) -> DilationEstimate:
    """Eqs. (3.8)-(3.11) from measured profiles at one instant, in any geometry.

    Parameters
    ----------
    geometry : any :class:`~analysis.core.geometry.Geometry` (planar, axisymmetric, half cylinder)
    q_exit_m3 : volume discharged so far [m^3] (planar: [m^2] per unit depth), e.g. ``q t`` Eq. (3.9)
    fcb_z_m, fcb_m : the FCB as heights [m] and its radius (axisymmetric) or left-branch offset
        (planar, signed) [m] at each height
    surface_s_m, surface_z_m : the top surface, offsets (radii) [m] and heights [m]
    initial_surface_z_m : the level of the surface before discharge [m]
    fcb_right_m : the planar right branch [m] (None: symmetric, ``fcb_m`` then being the half
        width)

    Returns
    -------
    DilationEstimate
    """
    q_flow = geometry.enclosed_volume(fcb_z_m, fcb_m, fcb_right_m)
    q_cone = geometry.displaced_volume(surface_s_m, surface_z_m, initial_surface_z_m)
    return DilationEstimate(q_flow, q_cone, q_exit_m3, dilation(q_exit_m3, q_cone, q_flow))


@dataclass(frozen=True)
class DilationEstimate:
    """The dilation from one instant's profiles (:func:`dilation_from_profiles`).

    Attributes
    ----------
    q_flow : volume inside the FCB, Eq. (3.8) [m^3; planar m^2 per unit depth]
    q_cone : volume displaced below the initial surface [m^3; planar m^2]
    q_exit : volume discharged [m^3; planar m^2], Eq. (3.9)
    psi : the dilation, Eq. (3.11) [-]
    """

    q_flow: float
    q_cone: float
    q_exit: float
    psi: float
