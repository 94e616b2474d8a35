"""The simulator's ground truth, read from a run's log (no pymunk), in the form the scorecard
compares with: offsets from the outlet axis at the marker levels.

Choices (documented for the scorecard):

- **Fully developed FCB**: the time average, over the frames in which 20-60 % of the
  particles that will leave have left, of each truth definition's boundary per side
  (displacement, 1 % of the axis speed, one diameter per second; :mod:`dem.truth`), then
  interpolated to the level heights. Before 20 % the channel is still growing; after 60 % the
  surface has come down through the upper levels.
- **FCB at a time**: the frame nearest that time.
- **Dilation**: the mean of the frames' flowing-zone dilation over the same window.
- **B measured**: the median over rows of the B(z) the simulator regressed from its
  time-averaged field (summary ``kinematic_B``), over the rows where that regression resolves
  B (``|B| > 2`` standard errors; plug-flow rows do not).
- **Speed profile at a level**: the time average of the coarse-grained downward speed over
  the window, at the row nearest the level.
"""

from __future__ import annotations

import warnings

import numpy as np

from silo_io.run_log import RunLog

WINDOW = (0.2, 0.6)


def window_frames(log: RunLog, window=WINDOW) -> np.ndarray:
    """The /truth frames in the discharge window (by share of the final exits).

    Parameters
    ----------
    log : the run's log
    window : (first, last) shares of the final exits [-]

    Returns
    -------
    numpy.ndarray of int
        frame indices
    """
    out = np.array([d["discharged"] for d in log.discharge], float)
    total = out[-1] if len(out) else 0.0
    if total <= 0:
        return np.arange(0)
    share = out / total
    idx = np.nonzero((share >= window[0]) & (share <= window[1]))[0]
    return idx if len(idx) else np.array([int(np.argmin(abs(share - np.mean(window))))])


def fcb_truth_at_levels(log: RunLog, z_levels_m, frames=None) -> dict[str, dict[str, np.ndarray]]:
    """The truth FCB at the levels, averaged over frames.

    Parameters
    ----------
    log : the run's log
    z_levels_m : heights [m]
    frames : the /truth frames to average (default: the fully developed window)

    Returns
    -------
    dict
        definition -> ``{"left": offsets, "right": offsets}`` [m from the outlet axis]
    """
    return _boundaries_at_levels(log, z_levels_m, frames, "definitions")


def has_sweep(log: RunLog) -> bool:
    """Whether the log's /truth/fcb carries the threshold sweep (:mod:`silo_io.fcb_definitions`).

    Parameters
    ----------
    log : the run's log

    Returns
    -------
    bool
    """
    return bool(log.fcb) and bool(log.fcb[0].get("sweep"))


def fcb_sweep_at_levels(log: RunLog, z_levels_m, frames=None) -> dict[str, dict[str, np.ndarray]]:
    """The truth FCB of every threshold of the sweep at the levels, averaged over frames as
    :func:`fcb_truth_at_levels` averages the headline definitions.

    Parameters
    ----------
    log : the run's log
    z_levels_m : heights [m]
    frames : the /truth frames to average (default: the fully developed window)

    Returns
    -------
    dict
        sweep definition name (``kind@value``) -> ``{"left": offsets, "right": offsets}``
        [m from the outlet axis]; empty for a log without the sweep (:func:`has_sweep`)
    """
    if not has_sweep(log):
        return {}
    return _boundaries_at_levels(log, z_levels_m, frames, "sweep")


def _boundaries_at_levels(log: RunLog, z_levels_m, frames, key: str):
    frames = window_frames(log) if frames is None else np.atleast_1d(frames)
    axis = log.geometry["outlet_centre_m"]
    z_levels = np.asarray(z_levels_m, float)
    out = {}
    for name in log.fcb[0][key]:
        acc = {"left": [], "right": []}
        for i in frames:
            f = log.fcb[i]
            z = np.asarray(f["z_m"], float)
            for side, side_key in (("left", "left_m"), ("right", "right_m")):
                v = np.asarray(f[key][name][side_key], float) - axis
                ok = np.isfinite(v)
                acc[side].append(
                    np.interp(z_levels, z[ok], v[ok], left=np.nan, right=np.nan)
                    if ok.sum() >= 2
                    else np.full(len(z_levels), np.nan)
                )
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # levels no frame reaches: NaN
            out[name] = {
                s: np.nanmean(np.array(a), axis=0) if a else np.full(len(z_levels), np.nan)
                for s, a in acc.items()
            }
    return out


def frame_at(log: RunLog, t_s: float) -> int:
    """The /truth frame nearest a time.

    Parameters
    ----------
    log : the run's log
    t_s : the time since opening [s]

    Returns
    -------
    int
    """
    return int(np.argmin([abs(f["t_s"] - t_s) for f in log.fcb]))


def dilation_truth(log: RunLog) -> float:
    """The mean flowing-zone dilation over the fully developed window.

    Parameters
    ----------
    log : the run's log

    Returns
    -------
    float
        [-]
    """
    vals = [log.dilation[i]["dilation"] for i in window_frames(log)]
    vals = [v for v in vals if v is not None and np.isfinite(v)]
    return float(np.mean(vals)) if vals else float("nan")


def resolved_B_rows(log: RunLog, t_ratio: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """The summary's B(z) rows where the regression ``u = B dw/dx`` resolves B,
    ``|B| / stderr > t_ratio``.

    Parameters
    ----------
    log : the run's log
    t_ratio : the least ``|B| / stderr`` [-]

    Returns
    -------
    z_m, B_m : numpy.ndarray
        heights [m] and B [m] (empty without a summary)
    """
    if log.summary is None:
        return np.zeros(0), np.zeros(0)
    kin = log.summary.kinematic_B
    z, B, se = (np.array(v, float) for v in (kin.z_m, kin.B_m, kin.stderr_m))
    ok = np.isfinite(B) & np.isfinite(se) & (np.abs(B) > t_ratio * se)
    return z[ok], B[ok]


def B_truth(log: RunLog, t_ratio: float = 2.0) -> float:
    """The simulator's measured kinematic constant: the median of its B(z) over the rows where the
    regression ``u = B dw/dx`` resolves B, ``|B| / stderr > t_ratio``. Rows of plug flow (a
    tall silo's upper part, where the channel fills the width) have ``u`` and ``dw/dx`` both
    near zero, so their B is noise about 0; counting them took the tall silo's median to about
    1 mm while its converging zone measures 13-50 mm.

    Parameters
    ----------
    log : the run's log
    t_ratio : the least ``|B| / stderr`` [-]

    Returns
    -------
    float
        [m]
    """
    _, B = resolved_B_rows(log, t_ratio)
    return float(np.median(B)) if len(B) else float("nan")


def speed_profile_truth(log: RunLog, z_m: float, offsets_m) -> np.ndarray:
    """The time-averaged downward speed on the field row nearest a height (fully developed
    window).

    Parameters
    ----------
    log : the run's log, read with fields
    z_m : the height [m]
    offsets_m : offsets from the outlet axis [m]

    Returns
    -------
    numpy.ndarray
        [m/s]
    """
    if not log.fields:
        raise ValueError("run log: no /truth/fields frames (read it with fields=True)")
    frames = [i for i in window_frames(log) if i < len(log.fields)]
    f0 = log.fields[frames[0]] if frames else log.fields[0]
    cell = float(f0.get("cell_m", np.nan))
    nz, nx = f0["vz"].shape
    row = min(max(int(z_m / cell), 0), nz - 1)
    w = np.nanmean([-log.fields[i]["vz"][row] for i in frames], axis=0)
    x = (np.arange(nx) + 0.5) * cell - log.geometry["outlet_centre_m"]
    return np.interp(np.asarray(offsets_m, float), x, np.nan_to_num(w))
