"""The inverse section's closing reasons (why our chapter-8 numbers differ from the
thesis's), every number read from the section's numbers (:meth:`InverseSection.numbers
<analysis.report.inverse.InverseSection.numbers>`), none typed by hand (issue 13 item 4)."""

from __future__ import annotations

import numpy as np

from analysis.report.tools import Report, fmt
from analysis.thesis.loaders import load_table_3_6


def why_ours_differ(rep: Report, numbers: dict, q_exit: float) -> None:
    """The section's closing reasons, every number read from ``numbers`` (issue 13 item 4).

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    numbers : :meth:`~analysis.report.inverse.InverseSection.numbers`
    q_exit : the discharge rate the checks compare with [m^3/s]
    """
    rep.md += [
        "**Why ours differ from the thesis's.**",
        "- " + _fits_line(numbers),
        "- " + _fcb_line(numbers),
        "- The level-6 profile and its influx depend on the interpolation across the "
        "FCB and on which minimum each path fit finds (`fit_path` multi-starts, issue 14): "
        f"q_1 is {versus(numbers['influx_bilinear'], q_exit)} q_exit with the bilinear "
        f"field, {versus(numbers['influx_jump'], q_exit)} with the jump-preserving one "
        "(thesis 3.4 % above, Eq. (8.27)).",
        "- " + _fan_line(numbers),
        "",
    ]


def _fits_line(numbers: dict) -> str:
    """How exact the path fits are, and their start speeds against the thesis's."""
    ours = [numbers[f"fcb_{T}s"][n] for T in (10, 20) for n in numbers[f"fcb_{T}s"]]
    F = np.concatenate([o["trial_F"] for o in ours])
    thesis_F = np.concatenate([numbers[f"thesis_{T}s"]["F"] for T in (10, 20)])
    speeds = "; ".join(
        f"{VARIANT_NAMES.get(n, n)}: {_signed_range(ratios)}"
        for n, ratios in _start_speed_ratios(numbers).items()
    )
    return (
        f"The fits are exact or nearly (F at most {fmt(np.nanmax(F), '.2g')} s^2 against the "
        f"thesis's {fmt(np.min(thesis_F), '.1f')}-{fmt(np.max(thesis_F), '.0f')} s^2): with as "
        "many residuals as unknowns (or one fewer, in the thesis's own form), the times do "
        "not single out one path, and the solution depends on the start and the optimiser. "
        "Our start speeds against the thesis's at the same trial radius, both times: "
        f"{speeds}."
    )


#: How the closing reasons name the path variants.
VARIANT_NAMES = {"thesis": "the thesis's form"}


def _start_speed_ratios(numbers: dict) -> dict:
    """variant -> our start speed over the thesis's, every trial of both times."""
    names = numbers["fcb_10s"].keys()
    return {
        n: np.concatenate(
            [
                numbers[f"fcb_{T}s"][n]["trial_v_z0"] / numbers[f"thesis_{T}s"]["v_z0"]
                for T in (10, 20)
                if n in numbers[f"fcb_{T}s"]
            ]
        )
        for n in names
    }


def _signed_range(ratio) -> str:
    """``"14-40 % below"`` (or above, or ``"-20 to +87 %"`` where the signs differ)."""
    d = 100 * (np.asarray(ratio, float) - 1)
    lo, hi = round(float(np.nanmin(d))), round(float(np.nanmax(d)))
    if hi < 0:
        return f"{_range(d)} % below"
    if lo > 0:
        return f"{_range(d)} % above"
    return f"{lo:+d} to {hi:+d} %"


def _fcb_line(numbers: dict) -> str:
    """The chosen starts and radii at 20 s and 10 s against the thesis's choices."""
    if any("to the outlet" not in numbers[f"fcb_{T}s"] for T in (10, 20)):
        return "The to-the-outlet path fits failed at 10 s or 20 s (above), so no start is chosen."
    ours20, th20 = numbers["fcb_20s"]["to the outlet"], numbers["thesis_20s"]
    ours10, th10 = numbers["fcb_10s"]["to the outlet"], numbers["thesis_10s"]
    radii = ", ".join(
        fmt(r, ".0f", 1000) for r in ours20["chosen_r_m"][1 : len(th20["chosen_r_m"]) + 1]
    )
    k = int(np.argmin(np.abs(ours10["trial_r0_m"] - th10["chosen_r0_m"])))
    return (
        f"At 20 s the volume balance picks the start {fmt(ours20['chosen_r0_m'], '.0f', 1000)} "
        f"mm (thesis {fmt(th20['chosen_r0_m'], '.0f', 1000)} mm), radii {radii} mm against "
        f"{', '.join(fmt(r, '.1f', 1000) for r in th20['chosen_r_m'])} mm. At 10 s it picks "
        f"{fmt(ours10['chosen_r0_m'], '.0f', 1000)} mm where the thesis picks "
        f"{fmt(th10['chosen_r0_m'], '.0f', 1000)} mm: our Q_flow above the top node (a straight "
        "line to the crater's rim) is smaller than the thesis's unprinted one, so at the "
        f"thesis's start our dQ/Q_exit is {fmt(ours10['trial_dq'][k], '+.3f')}, not 0."
    )


def _fan_line(numbers: dict) -> str:
    """The stream-tube fan's edge against Table 3.6 where the steady fan applies."""
    st = numbers.get("stream_tubes")
    if not st:
        return "The stream-tube fan did not fit Table 8.1 (above)."
    t36 = load_table_3_6()
    z = np.asarray(st["z_m"], float)
    mid = (z > 0.15) & (z <= 0.5 + 1e-9)
    inside = 1000 * (np.interp(z[mid], t36["z_m"], t36["concentric_m"]) - st["fcb_m"][mid])
    return (
        "The stream-tube fan is steady: it reads the waiting of the feeding zone as slow "
        "flow, so its edge is not the FCB near the top or at level 1; at "
        f"{z[mid][0]:.1f}-{z[mid][-1]:.1f} m it lies {_range(inside)} mm "
        f"{'inside' if np.median(inside) > 0 else 'outside'} Table 3.6."
    )


def _range(v) -> str:
    """``"26-38"``: the rounded extremes of magnitudes (one number if they agree)."""
    lo, hi = (round(float(x)) for x in (np.nanmin(np.abs(v)), np.nanmax(np.abs(v))))
    return f"{lo}" if lo == hi else f"{lo}-{hi}"


def versus(check: dict, q_exit: float) -> str:
    """An influx check's q_1 against q_exit, read from the result.

    Parameters
    ----------
    check : an influx check's numbers (``q1_m3_s`` [m^3/s])
    q_exit : the discharge rate [m^3/s]

    Returns
    -------
    str
        e.g. ``"8.0 % above"``
    """
    d = (check["q1_m3_s"] - q_exit) / q_exit
    return f"{100 * abs(d):.1f} % {'above' if d > 0 else 'below'}"
