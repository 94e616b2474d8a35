"""Geometry objects against closed-form areas, volumes and fluxes."""

import math

import numpy as np
import pytest
from scipy.integrate import trapezoid

from analysis.core.geometry import (
    AxisymmetricGeometry,
    Geometry,
    HalfCylinderGeometry,
    PlanarGeometry,
    geometry_from_header,
)


def test_planar_linear_channel_area():
    """c(z) = 0.05 + 0.2 z on both sides over 0..0.5 m: area = 2 (0.05 z + 0.1 z^2) = 0.1."""
    g = PlanarGeometry(0.65, 0.325)
    z = np.linspace(0, 0.5, 11)
    assert g.enclosed_volume(z, 0.05 + 0.2 * z) == pytest.approx(0.1, rel=1e-12)
    # clipped at the walls: a channel wider than the silo encloses the whole width
    assert g.enclosed_volume(z, np.full_like(z, 1.0)) == pytest.approx(0.65 * 0.5)
    # eccentric outlet against the left wall: only the right branch counts
    ge = PlanarGeometry(0.65, 0.0325)
    assert ge.enclosed_volume(z, -np.full_like(z, 0.1), np.full_like(z, 0.1)) == pytest.approx(
        (0.0325 + 0.1) * 0.5
    )


def test_planar_crater_and_flux():
    g = PlanarGeometry(0.6, 0.3)
    beta = 34.0
    t = math.tan(math.radians(beta))
    h = 0.1  # crater depth; reach 0.1/t = 0.148 m < 0.3 m: a full V, area h^2 / t
    assert g.cone_volume(h, beta) == pytest.approx(h * h / t, rel=1e-12)
    s = np.linspace(-0.3, 0.3, 2001)
    surface = 0.5 - np.clip(h - t * np.abs(s), 0, None)
    assert g.displaced_volume(s, surface, 0.5) == pytest.approx(h * h / t, rel=1e-4)
    # a deep crater is clipped by the walls: (5.2)'s planar form h_c = (A + W^2 tan(b)/4) / W
    deep = 0.5
    A = g.cone_volume(deep, beta)
    assert deep == pytest.approx((A + 0.6**2 * t / 4) / 0.6, rel=1e-12)
    assert g.flux(s, np.full_like(s, 0.02)) == pytest.approx(0.6 * 0.02, rel=1e-12)


def test_axisymmetric_and_half_cylinder():
    R = 0.325
    g, h = AxisymmetricGeometry(R), HalfCylinderGeometry(R)
    z = np.linspace(0, 0.87, 101)
    # cylinder of the full radius
    assert g.enclosed_volume(z, np.full_like(z, R)) == pytest.approx(math.pi * R**2 * 0.87)
    assert h.enclosed_volume(z, np.full_like(z, R)) == pytest.approx(math.pi * R**2 * 0.87 / 2)
    # cone of depth 0.1 at 34 deg: pi h^3 / (3 tan^2 b)
    t = math.tan(math.radians(34))
    assert g.cone_volume(0.1, 34) == pytest.approx(math.pi * 0.1**3 / (3 * t**2), rel=1e-12)
    r = np.linspace(0, R, 4001)
    surf = 0.87 - np.clip(0.1 - t * r, 0, None)
    assert g.displaced_volume(r, surf, 0.87) == pytest.approx(g.cone_volume(0.1, 34), rel=1e-4)
    # uniform downward speed: flux = pi R^2 w; the half cylinder carries half
    assert g.flux(r, np.full_like(r, 0.01)) == pytest.approx(math.pi * R**2 * 0.01, rel=1e-12)
    assert h.flux(r, np.full_like(r, 0.01)) == pytest.approx(math.pi * R**2 * 0.01 / 2, rel=1e-12)


def test_header_and_bad_samples():
    g = geometry_from_header({"kind": "planar", "width_m": 0.4, "outlet_centre_m": 0.2})
    assert isinstance(g, PlanarGeometry) and g.wall_offsets_m == (-0.2, 0.2)
    assert isinstance(
        geometry_from_header({"kind": "half-cylinder", "radius_m": 0.325}), HalfCylinderGeometry
    )
    with pytest.raises(ValueError, match="kind: expected planar"):
        geometry_from_header({"kind": "conical"})
    with pytest.raises(ValueError, match="z_m: expected strictly increasing"):
        g.enclosed_volume([0.0, 0.2, 0.1], [0.1, 0.1, 0.1])


# ---------------------------------------------------------------- the Geometry protocol

GEOMETRIES = [
    PlanarGeometry(0.65, 0.325, 0.065),
    PlanarGeometry(0.4, 0.05, 0.07, depth_m=0.2),
    AxisymmetricGeometry(0.3, 0.06),
    HalfCylinderGeometry(0.325, 0.065),
]


@pytest.mark.parametrize("g", GEOMETRIES, ids=lambda g: f"{g.kind}")
def test_every_geometry_implements_the_protocol_consistently(g):
    """Closed forms: the strip weight integrates to the plan area over the section (a
    conservation check), the area between the axis and the wall is the section's share, the
    outlet's whole share reaches its half width, the heap is Eq. (5.1)'s cone at the wall."""
    assert isinstance(g, Geometry)
    lo, hi = g.wall_offsets_m
    if g.coordinates == "cartesian":
        s = np.linspace(lo, hi, 2001)
        assert set(g.branches) == {"left", "right"}
    else:
        s = np.linspace(0.0, hi, 2001)
        assert set(g.branches) == {"radial"}
    assert trapezoid(g.flux_weight(s), s) == pytest.approx(g.plan_area_m2(), rel=1e-6)
    assert float(g.area_between(s[0], s[-1])) == pytest.approx(g.plan_area_m2(), rel=1e-12)
    assert g.flux(s, np.ones_like(s)) == pytest.approx(g.plan_area_m2(), rel=1e-6)
    assert abs(float(g.outlet_offsets(1.0))) == pytest.approx(g.outlet_half_width_m, rel=1e-12)
    assert g.contains([0.0, 0.5 * hi, 1.01 * hi], [0.1, 0.1, 0.1]).tolist() == [True, True, False]
    assert not g.contains([0.0], [-0.01])[0]
    # the heap at 45 deg: triangles up to each wall (planar); the cylinder of height R less
    # Eq. (5.1)'s crater of depth R (cylindrical)
    R = g.outer_wall_m
    want = (
        sum(w * w / 2 for w in (lo, hi)) * g.scale
        if g.coordinates == "cartesian"
        else g.plan_area_m2() * R - g.cone_volume(R, 45.0)
    )
    assert g.heap_volume(45.0) == pytest.approx(want, rel=1e-9)


def test_perimeters_are_the_walls_of_each_section():
    assert PlanarGeometry(0.65, 0.325).perimeter_m() == 2.0
    assert AxisymmetricGeometry(0.3).perimeter_m() == pytest.approx(2 * np.pi * 0.3)
    assert HalfCylinderGeometry(0.3).perimeter_m() == pytest.approx(np.pi * 0.3 + 0.6)


def test_no_module_outside_the_geometry_module_tests_a_geometry_class():
    """Issue 13 item 2: methods ask the protocol, never isinstance(..., *Geometry)."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[4] / "analysis"
    hits = [
        f"{p.relative_to(root)}:{i + 1}"
        for p in root.rglob("*.py")
        if p.name != "geometry.py"
        for i, line in enumerate(p.read_text().splitlines())
        if re.search(r"isinstance\([^)]*Geometry", line)
    ]
    assert hits == []


def test_a_tables_geometry_is_built_once_per_header():
    """Issue 13 item 2: every method reading a table shares one parsed geometry object."""
    from analysis.core.geometry import geometry_of
    from silo_io.residence_table import ResidenceTable, geometry_dict

    hdr = geometry_dict("planar", width_m=0.4, outlet_centre_m=0.2, outlet_width_m=0.07)
    rows = [{"test": "a", "level": 1, "z_m": 0.1, "offset_m": 0.0, "tracer": 1, "residence_s": 1.0}]
    a = ResidenceTable.from_rows(rows, geometry=hdr)
    b = ResidenceTable.from_rows(rows, geometry=dict(hdr))
    assert geometry_of(a) is geometry_of(b)
    assert geometry_of(a) == PlanarGeometry(0.4, 0.2, 0.07)
    bad = ResidenceTable.from_rows(rows, geometry={"kind": "planar", "width_m": 0.4})
    with pytest.raises(ValueError, match=r"geometry header \(planar\): missing outlet_centre_m"):
        geometry_of(bad)
