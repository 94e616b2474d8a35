"""Report sections computed, then rendered from the result alone (issue 13 item 4): the data
set's FCB section and the engineering model's section change their text when their result is
perturbed, and nothing else is read to write it."""

import dataclasses

import numpy as np

from analysis.report.kinematic import KinematicSection, render_kinematic
from analysis.report.residence import compute_dataset, render_dataset
from analysis.report.tools import Report
from tests.unit.analysis.methods.test_intervals import _noisy_levels


def _text(rep: Report) -> str:
    return "\n".join(rep.md)


def test_dataset_section_renders_its_result(tmp_path):
    table = _noisy_levels(1)
    measured = (np.array([0.1, 0.2, 0.3]), np.array([0.05, 0.05, 0.05]))
    result = compute_dataset(table, 15.0, measured)  # jump threshold 5 s
    # the sharp boundary at 50 mm: the jump rule brackets it between the 40 and 60 mm rings
    assert np.allclose(np.abs(result.columns["jump rule (right)"].fcb_m), 0.05)
    assert np.allclose(result.columns["jump rule (right)"].diff_m, 0.0, atol=1e-12)

    def text(r):
        rep = Report(tmp_path, "t")
        render_dataset(rep, "X", "X", table, 15.0, r, {}, measured=measured)
        return _text(rep)

    base = text(result)
    # z, measured, then each column's FCB, interval and difference: jump rule left, right
    assert "| 0.10 | 50 | 50 | 40-60 | +0 | 50 | 40-60 | +0 |" in base
    col = result.columns["jump rule (right)"]
    moved = dataclasses.replace(
        result,
        columns=result.columns
        | {
            "jump rule (right)": dataclasses.replace(
                col, fcb_m=col.fcb_m + 0.01, diff_m=col.diff_m + 0.01
            )
        },
    )
    assert "| 0.10 | 50 | 50 | 40-60 | +0 | 60 | 40-60 | +10 |" in text(moved)


def _kinematic(B_m=0.0066, thesis_rms=12.5) -> KinematicSection:
    """A made-up result on the three levels of :func:`_noisy_levels` (no fit is run)."""
    z = np.array([0.1, 0.2, 0.3])
    s = np.linspace(0, 0.15, 5)
    fcb = {"left": np.full(3, -0.05), "right": np.full(3, 0.05)}
    fit = {
        "B_m": B_m,
        "B_m_ci95": 0.0005,
        "top_layer_m": 0.02,
        "top_layer_m_ci95": 0.01,
        "rms_s": 1.5,
        "at_bound": [],
    }
    return KinematicSection(
        centre_line={
            "B_m": 0.006,
            "B_m_ci95": 0.001,
            "rms_s": 2.0,
            "B_per_level": {"z_m": z, "B_m": np.array([0.005, 0.006, 0.007])},
        },
        fits={"B and h_t fitted": fit},
        fit_failures=[],
        B_m=B_m,
        top_layer_m=0.02,
        thesis={"B_m": 0.0066, "top_layer_m": 0.1},
        thesis_params_rms_s=thesis_rms,
        recorded=39,
        z_m=z,
        curve_s_m=s,
        curves={"ours": (B_m, 0.02, np.ones((3, 5))), "thesis": (0.0066, 0.1, np.ones((3, 5)))},
        speed_s_m=s,
        speed_w_m_s=np.ones((3, 5)),
        axis_z_m=z,
        axis_w_m_s=np.ones(3),
        axis_semi=np.ones(3),
        q_mean_m3_s=1e-3,
        area_m2=0.3,
        half_width_m=0.15,
        R_over_B=0.15 / B_m,
        fcb={"z_m": z, "trajectory_type_m": fcb, "flux_99_m": fcb, "centre_1pct_m": fcb},
        trajectories=((1, [np.zeros((2, 2))]), (2, [np.zeros((2, 2))])),
        sensitivity={},
    )


def test_kinematic_section_renders_its_result(tmp_path):
    table = _noisy_levels(1)

    def text(k):
        rep = Report(tmp_path, "t")
        render_kinematic(rep, "X", "X", table, k)
        return _text(rep)

    base = text(_kinematic())
    assert "| B and h_t fitted | 6.60 ± 0.50 | 0.020 ± 0.01 | 1.5 |" in base
    assert "| thesis's parameters | 6.60 | 0.100 | 12.5 |" in base
    assert "over 39 recorded tracers" in base
    assert "0.10 m: 5.0, 0.20 m: 6.0, 0.30 m: 7.0 mm" in base
    assert "| B and h_t fitted | 7.00 ± 0.50 |" in text(_kinematic(B_m=0.007))
    assert "| thesis's parameters | 6.60 | 0.100 | 20 |" in text(_kinematic(thesis_rms=20.0))
    for png in ("x_model_vs_measured.png", "x_velocity.png", "x_model_fcb.png"):
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"
