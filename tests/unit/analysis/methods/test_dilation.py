"""Dilation (3.9): Table 3.8 reproduced, and (3.10) against the measured rate."""

import math

import numpy as np
import pytest

from analysis.core.geometry import HalfCylinderGeometry, PlanarGeometry
from analysis.methods.dilation import (
    dead_zone_volume,
    dilation,
    flowing_bulk_density,
    mean_discharge_rate,
)
from analysis.thesis.loaders import read_data_file


def _table_3_8():
    _, rows, _ = read_data_file("table_3_8_dilation.csv")
    return [{k: float(v) for k, v in r.items()} for r in rows]


def test_table_3_8_reproduced():
    """psi = (Q_exit - Q_cone) / Q_flow per row within 0.15 points of the printed dilation
    (rounding of the printed volumes), 17.1-18.6 %, mean 17.8 %; thesis: 17.1-18.5, 17.7."""
    rows = _table_3_8()
    psi = []
    for r in rows:
        p = dilation(r["q_exit_cm3"] * 1e-6, r["q_cone_cm3"] * 1e-6, r["q_flow_cm3"] * 1e-6)
        psi.append(100 * p)
        assert 100 * p == pytest.approx(r["dilation_pct"], abs=0.15)
        assert r["q_exit_cm3"] == pytest.approx(497.0 * r["time_s"], rel=1e-9)  # (3.9), q = 4.97e-4
    assert min(psi) >= 17.0 and max(psi) <= 18.7
    assert np.mean(psi) == pytest.approx(17.7, abs=0.1)  # SPEC 4.2: mean 17.7 %
    # the printed 30 s Q_flow (287204.4 cm^3) would give 1.9 %: the typo the data file corrects
    r30 = next(r for r in rows if r["time_s"] == 30)
    assert 100 * dilation(r30["q_exit_cm3"], r30["q_cone_cm3"], r30["q_flow_printed_cm3"]) < 2
    # 3.9: dilation stabilised at 17.7 % -> flowing bulk density 456.5 kg/m^3 from 554.7
    assert flowing_bulk_density(554.7, 0.177) == pytest.approx(456.5, abs=0.1)


def test_mean_discharge_rate_3_10():
    """(3.10) for the model silo (R = 325 mm, H = 870 mm, beta = 34 deg, T = 246 s) gives
    4.88e-4 m^3/s; the thesis uses 4.97e-4 (1.8 % more), which (3.10) reaches with H = 0.88 m:
    the text gives the fill both as 870 mm and "around 900 mm" (3.2.1.2)."""
    g = HalfCylinderGeometry(0.325)
    q = mean_discharge_rate(g, 0.87, 34.0, 246.0)
    expect = math.pi * 0.325**2 / (2 * 246) * (0.87 - 2 / 3 * 0.325 * math.tan(math.radians(34)))
    assert q == pytest.approx(expect, rel=1e-12)
    assert q == pytest.approx(4.88e-4, rel=0.005)
    assert mean_discharge_rate(g, 0.88, 34.0, 246.0) == pytest.approx(4.97e-4, rel=0.01)


def test_planar_dead_zone():
    g = PlanarGeometry(0.6, 0.3)
    t = math.tan(math.radians(30))
    assert dead_zone_volume(g, 30) == pytest.approx(2 * 0.3**2 * t / 2)
    with pytest.raises(ValueError, match="q_flow: expected a positive volume"):
        dilation(1.0, 0.0, 0.0)


def test_dilation_from_profiles_planar_and_axisymmetric():
    """Manufactured profiles with closed-form volumes: a straight-sided channel of half width
    c up to height H, a V crater of depth h at 45 deg; psi = (Q_exit - Q_cone) / Q_flow."""
    from analysis.core.geometry import HalfCylinderGeometry, PlanarGeometry
    from analysis.methods.dilation import dilation_from_profiles

    c, H, h, z0 = 0.05, 0.4, 0.1, 0.5
    z = np.linspace(0.0, H, 41)
    s = np.linspace(-0.2, 0.2, 401)
    surf = z0 - np.clip(h - np.abs(s), 0.0, None)  # V of depth h, slope 1
    planar = PlanarGeometry(width_m=0.4, outlet_centre_m=0.2)
    q_flow, q_cone = 2 * c * H, h * h  # rectangle; triangle h x 2h / 2
    q_exit = q_cone + 0.15 * q_flow
    got = dilation_from_profiles(planar, q_exit, z, np.full_like(z, c), s, surf, z0)
    assert got.q_flow == pytest.approx(q_flow, rel=1e-9)
    assert got.q_cone == pytest.approx(q_cone, rel=1e-4)
    assert got.psi == pytest.approx(0.15, rel=1e-3)
    # asymmetric branches: left at -c, right at 2c -> area 3 c H
    got = dilation_from_profiles(
        planar, q_exit, z, np.full_like(z, -c), s, surf, z0, fcb_right_m=np.full_like(z, 2 * c)
    )
    assert got.q_flow == pytest.approx(3 * c * H, rel=1e-9)
    # half cylinder: cylinder of radius c (pi c^2 H / 2), cone of depth h at 45 deg (pi h^3 / 6)
    half = HalfCylinderGeometry(radius_m=0.325)
    r = np.linspace(0.0, 0.3, 3001)
    surf_r = z0 - np.clip(h - r, 0.0, None)
    q_flow, q_cone = np.pi * c * c * H / 2, np.pi * h**3 / 6
    got = dilation_from_profiles(
        half, q_cone + 0.177 * q_flow, z, np.full_like(z, c), r, surf_r, z0
    )
    assert got.q_cone == pytest.approx(q_cone, rel=1e-4)
    assert got.psi == pytest.approx(0.177, rel=1e-3)
