"""The inverse section's prose reads its influx numbers from the result (issue 13 item 4): the
sentence changes with the numbers, and says above or below by the sign."""

from analysis.report.inverse_prose import versus


def test_versus_reads_the_check():
    q_exit = 4.97e-4
    assert versus({"q1_m3_s": 5.37e-4}, q_exit) == "8.0 % above"
    assert versus({"q1_m3_s": 3.69e-4}, q_exit) == "25.8 % below"
    assert versus({"q1_m3_s": 3.70e-4}, q_exit) != versus({"q1_m3_s": 3.69e-4}, q_exit)


def _numbers(v_scale=0.8, chosen10=0.12, fan_shift=0.03):
    """The inverse section's numbers, made up: our start speeds ``v_scale`` x the thesis's,
    the 10 s start ``chosen10`` [m], the fan ``fan_shift`` [m] inside Table 3.6."""
    import numpy as np

    from analysis.thesis.loaders import load_table_3_6

    t36 = load_table_3_6()
    thesis = {
        T: {
            "r0_m": np.array([0.10, 0.12, 0.15]),
            "v_z0": np.array([0.02, 0.015, 0.01]),
            "F": np.array([0.7, 5.0, 95.0]),
            "chosen_r0_m": 0.10 if T == 10 else 0.15,
            "chosen_r_m": np.array([0.1382, 0.1316, 0.1270, 0.1047, 0.0649]),
        }
        for T in (10, 20)
    }
    ours = {
        T: {
            name: {
                "trial_r0_m": thesis[T]["r0_m"],
                "trial_v_z0": v_scale * thesis[T]["v_z0"],
                "trial_F": np.array([0.0, 1e-3, 0.02]),
                "trial_dq": np.array([0.086, 0.0, -0.05]),
                "chosen_r0_m": chosen10 if T == 10 else 0.15,
                "chosen_r_m": np.array([0.15, 0.141, 0.130, 0.122, 0.078, 0.061, 0.0]),
            }
            for name in ("to the outlet", "thesis")
        }
        for T in (10, 20)
    }
    return {
        **{f"fcb_{T}s": ours[T] for T in (10, 20)},
        **{f"thesis_{T}s": thesis[T] for T in (10, 20)},
        "influx_bilinear": {"q1_m3_s": 5.37e-4},
        "influx_jump": {"q1_m3_s": 3.69e-4},
        "stream_tubes": {"z_m": t36["z_m"], "fcb_m": t36["concentric_m"] - fan_shift},
    }


def test_closing_reasons_read_every_number_from_the_results(tmp_path):
    """Each number of "Why ours differ" follows the results: perturb one, its text changes."""
    from analysis.report.inverse_prose import why_ours_differ
    from analysis.report.tools import Report

    def text(**kw):
        rep = Report(tmp_path, "t")
        why_ours_differ(rep, _numbers(**kw), 4.97e-4)
        return "\n".join(rep.md)

    base = text()
    assert "F at most 0.02 s^2 against the thesis's 0.7-95 s^2" in base
    assert "to the outlet: 20 % below" in base and "the thesis's form: 20 % below" in base
    assert "to the outlet: 10 % above" in text(v_scale=1.1)
    assert "At 10 s it picks 120 mm where the thesis picks 100 mm" in base
    assert "our dQ/Q_exit is +0.086" in base
    assert "At 10 s it picks 150 mm" in text(chosen10=0.15)
    assert "it lies 30 mm inside Table 3.6" in base
    assert "it lies 50 mm outside Table 3.6" in text(fan_shift=-0.05)


def test_closing_reasons_say_when_a_fit_failed(tmp_path):
    """Without a to-the-outlet fit at one time, the FCB reason says so instead of failing."""
    from analysis.report.inverse_prose import why_ours_differ
    from analysis.report.tools import Report

    numbers = _numbers()
    del numbers["fcb_10s"]["to the outlet"]
    rep = Report(tmp_path, "t")
    why_ours_differ(rep, numbers, 4.97e-4)
    assert "to-the-outlet path fits failed" in "\n".join(rep.md)
