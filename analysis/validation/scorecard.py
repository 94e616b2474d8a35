"""The scoreboard (SPEC section 8): every inference method on a synthetic experiment, scored
against the simulator's truth, and ensembles' means and spreads.

Per run (:func:`score_run`):

- **FCB** by the jump rule, the inverted V (per run) and the CoV peak (pooled over the
  repeats, as the thesis pooled BDC1-3): per level and side, the error ``|estimate| - |truth|``
  (positive: the method puts the FCB too far out) against each truth definition, in particle
  diameters and as a fraction of the half width; the RMS over the levels where both exist,
  and the share of levels the method answers.
- **Dilation** by Eqs. (3.8)-(3.11) from the inverted-V FCB, the surface (the log's surface profile,
  as a researcher would trace it through the wall) and ``Q_exit``, the volume discharged by
  then, at the middle of the fully developed window, against the simulator's flowing-zone
  dilation.
- **B** from the tracers (engineering-model fit, and the centre-line method) against the B the
  simulator measured in its velocity field.
- **Engineering model**: the RMS of its residence times [s], and as a share of the discharge.
- **Inverse (stream tubes)**: the fan's edges against the truth FCB, and its speeds at mid
  height against the simulator's speed there (RMS difference over the tubes, relative to the
  truth's peak speed), a third of the way up the levels, over all tubes and over the central
  half of them (the core, where the times determine the fan best); a fan with a tube faster
  than 10 times the truth's peak (squeezed to zero width) is counted as degenerate, not
  averaged. The fan is fitted to the field in
  equivalent steady time at the window's mean rate (:meth:`ResidenceField.steady_equivalent`),
  so its speeds are those of the flow in the window the truth averages.

- **Inverse (the thesis's time-dependent FCB)** at two early times, 5 % and 10 % of the
  discharge (the thesis's 10 s and 20 s are 4 % and 8 % of 246 s), by its method carried to
  planar data (:mod:`analysis.inverse.planar_fcb`): started on the highest level below the
  crater's apex, ``Q_cone`` from the log's surface profile at that time, ``psi`` the dilation
  inferred above (the truth's if that failed), the path times by Eq. (7.21) from the discharge
  record, against the truth FCB of the frame nearest that time.

Each score is a record of :mod:`analysis.validation.records`; the means and spreads over
repeats are :mod:`analysis.validation.ensemble`'s.

Wherever a rate enters, it is the synthetic experiment's discharge record (smoothed,
:func:`analysis.models.kinematic_fit.discharge_of`), so a feeder's varying rate is handled as the
thesis handled Test PCB's Eq. (6.4); tables without a record use the mean rate.
"""

from __future__ import annotations

import math

import numpy as np

from analysis.core.geometry import geometry_of
from analysis.core.tracer_groups import level_heights
from analysis.inverse.residence_field import ResidenceField
from analysis.inverse.stream_tubes import StreamTubeError, fit_stream_tubes
from analysis.methods.dilation import dilation_from_profiles
from analysis.methods.fcb_inverted_v import inverted_v
from analysis.methods.fcb_jump import jump_rule
from analysis.methods.intervals import (
    bootstrap_interval,
)
from analysis.models.kinematic_fit import (
    FitError,
    centre_line_B,
    discharge_of,
    fit_engineering_model,
)
from analysis.validation.fcb_scores import (
    BranchEstimates,
    PooledCovPeak,
    cov_peak_errors,
    fcb_errors,
    particle_diameter,
    pooled_cov_peak,
)
from analysis.validation.records import (
    DilationScore,
    EarlyScore,
    EarlyScores,
    FcbScores,
    InverseScore,
    KinematicScore,
    RunScore,
)
from analysis.validation.truth_extract import (
    B_truth,
    dilation_truth,
    fcb_sweep_at_levels,
    fcb_truth_at_levels,
    speed_profile_truth,
    window_frames,
)
from silo_io.residence_table import ResidenceTable
from silo_io.run_log import RunLog

#: a stream tube faster than this many times the truth's peak speed marks a degenerate fan
DEGENERATE_SPEED = 10.0


def score_fcb_methods(
    table: ResidenceTable,
    log: RunLog,
    pooled: ResidenceTable | PooledCovPeak | None = None,
    intervals: bool = True,
) -> FcbScores:
    """FCB errors of the three methods, with their intervals.

    Parameters
    ----------
    table : the synthetic experiment (:func:`analysis.validation.synthetic.synthetic_table`)
    log : its run's log, the truth
    pooled : all repeats' experiments, or their :func:`pooled_cov_peak` already computed, for
        the CoV peak (None: no CoV peak)
    intervals : False: the errors alone, no interval computed or scored (a template the
        adaptive seeding compares by its errors: the inverted V's 200 bootstrap refits were
        most of such a scoring)

    Returns
    -------
    FcbScores
    """
    g = log.geometry
    d = particle_diameter(log)
    half = g["width_m"] / 2
    T = table.experiment.discharge_time_s or float(np.nanmax(table.residence_s))
    _, z = level_heights(table)
    truth = fcb_truth_at_levels(log, z)
    # intervals (issue 14 item 2): the jump rule's bracketing rings; a bootstrap over markers
    # for the inverted V and (on the pooled repeats) the CoV peak
    iv = inverted_v(table, T)
    iv_interval = (
        bootstrap_interval(lambda t: inverted_v(t, T), table, estimate=iv) if intervals else None
    )
    methods = {
        "jump rule": fcb_errors(jump_rule(table, T), truth, z, d, half, None, intervals),
        "inverted V": fcb_errors(iv, truth, z, d, half, iv_interval, intervals),
    }
    if pooled is not None:
        if not intervals and not isinstance(pooled, PooledCovPeak):
            pooled = pooled_cov_peak(pooled, interval=False)
        methods["CoV peak"] = cov_peak_errors(pooled, truth, z, d, half)
    return FcbScores(
        methods=methods,
        truth=truth,
        z_m=z,
        diameter_m=d,
        half_width_m=half,
        sweep_truth=fcb_sweep_at_levels(log, z),
    )


def score_dilation(table: ResidenceTable, log: RunLog) -> DilationScore:
    """Dilation Eq. (3.11) from the inverted-V FCB and the surface, against the truth.

    Parameters
    ----------
    table : the synthetic experiment (:func:`analysis.validation.synthetic.synthetic_table`)
    log : its run's log, the truth

    Returns
    -------
    DilationScore
    """
    geom = geometry_of(table)
    e = table.experiment
    iv = inverted_v(table, e.discharge_time_s)
    frames = window_frames(log)
    k = int(frames[len(frames) // 2])
    t = log.fcb[k]["t_s"]
    surf = min(log.surface, key=lambda s: abs(s["t_s"] - t))
    axis = log.geometry["outlet_centre_m"]
    z = iv.z_m
    left, right = iv.fcb_m.get("left"), iv.fcb_m.get("right")
    ok = np.isfinite(left) & np.isfinite(right)
    truth = dilation_truth(log)
    if ok.sum() < 2:
        return DilationScore(t_s=t, truth=truth)
    D = geom.outlet_width_m
    zz = np.concatenate([[0.0], z[ok]])
    # the methods give distances from the axis on each side; the left branch is at -distance
    lo = np.concatenate([[-D / 2], -np.abs(left[ok])])
    hi = np.concatenate([[D / 2], np.abs(right[ok])])
    xs = np.asarray(surf["x_m"], float) - axis
    zs = np.asarray(surf["z_m"], float)
    good = np.isfinite(xs) & np.isfinite(zs)
    try:
        r = dilation_from_profiles(
            geom,
            float(discharge_of(e).volume_at(t)),
            zz,
            lo,
            xs[good],
            zs[good],
            e.fill_height_m,
            fcb_right_m=hi,
        )
    except ValueError:
        return DilationScore(t_s=t, truth=truth)
    return DilationScore(t_s=t, truth=truth, inferred=r.psi, error=r.psi - truth, estimate=r)


def score_kinematic(table: ResidenceTable, log: RunLog) -> KinematicScore:
    """B from the tracers (fit and centre line) against the simulator's; the model's RMS.

    Parameters
    ----------
    table : the synthetic experiment (:func:`analysis.validation.synthetic.synthetic_table`)
    log : its run's log, the truth

    Returns
    -------
    KinematicScore
    """
    B_true = B_truth(log)
    fit: dict = {}
    try:
        p, _ = fit_engineering_model(table)
        fit = {
            "B_fit_m": p["B_m"],
            "B_fit_ci95_m": p["B_m_ci95"],
            "top_layer_m": p["top_layer_m"],
            "rms_s": p["rms_s"],
            "rms_share": p["rms_s"] / table.experiment.discharge_time_s,
        }
    except FitError as exc:
        fit = {"fit_error": str(exc)}
    try:
        c, _ = centre_line_B(table)
        fit["B_centre_line_m"] = c["B_m"]
        fit["B_centre_line_ci95_m"] = c["B_m_ci95"]
    except FitError as exc:
        fit["centre_line_error"] = str(exc)

    def rel(B):
        return B / B_true - 1 if math.isfinite(B) and B_true > 0 else math.nan

    return KinematicScore(
        B_truth_m=B_true,
        **fit,
        B_fit_rel_error=rel(fit.get("B_fit_m", math.nan)),
        B_centre_line_rel_error=rel(fit.get("B_centre_line_m", math.nan)),
    )


def fan_fit(
    table: ResidenceTable,
    log: RunLog,
    *,
    n_tubes: int = 4,
    tube_mean: str = "sampled",
    planar_shares: str = "equal",
    discharge=None,
    rate_m3_s: float | None = None,
    starts=None,
    max_nfev: int = 2000,
    degree: int | None = None,
):
    """The stream-tube fan of a synthetic experiment as :func:`score_inverse` fits it: the
    jump-mode residence field made steady at the rate of the window the truth speeds average
    (:mod:`analysis.inverse.stream_tubes`).

    Parameters
    ----------
    table : the synthetic experiment
    log : its run (for the truth's window)
    n_tubes, tube_mean, planar_shares : as :func:`~analysis.inverse.stream_tubes.fit_stream_tubes`
    discharge : the experiment's :class:`~analysis.models.discharge.Discharge` when already
        built (a bootstrap's resamples share it: a record's is a fit), else from its header
    rate_m3_s : that window's discharge rate [m^3/s; planar m^2/s] when already known,
        else from ``log``
    starts, max_nfev, degree : as :func:`~analysis.inverse.stream_tubes.fit_stream_tubes`
        (the scorecard's fan: the centre-line start, 2000 evaluations, free at every level;
        other values for ``benchmarks/fan_starts.py``)

    Returns
    -------
    analysis.inverse.stream_tubes.StreamTubeFit
    """
    e = table.experiment
    discharge = discharge_of(e) if discharge is None else discharge
    rate = (
        _window_rate(log, discharge, float(e.discharge_rate_m3_s))
        if rate_m3_s is None
        else rate_m3_s
    )
    field = ResidenceField.from_table(table, e.discharge_time_s, mode="jump")
    field = field.steady_equivalent(discharge, rate)
    kw = dict(n_tubes=n_tubes, tube_mean=tube_mean, planar_shares=planar_shares)
    return fit_stream_tubes(
        geometry_of(table), field, rate, starts=starts, max_nfev=max_nfev, degree=degree, **kw
    )


def _window_rate(log: RunLog, discharge, mean_rate: float) -> float:
    """The discharge rate over the window the truth speeds average [m^3/s; planar m^2/s]:
    ``mean_rate`` when the log has no such window."""
    frames = window_frames(log)
    if not len(frames):
        return mean_rate
    t0, t1 = log.fcb[int(frames[0])]["t_s"], log.fcb[int(frames[-1])]["t_s"]
    if t1 <= t0:
        return mean_rate
    return float((discharge.volume_at(t1) - discharge.volume_at(t0)) / (t1 - t0))


def score_inverse(
    table: ResidenceTable,
    log: RunLog,
    n_tubes: int = 4,
    fan_bootstrap: int = 0,
    tube_mean: str = "sampled",
    planar_shares: str = "equal",
    degree: int | None = None,
) -> InverseScore:
    """The stream-tube fan against the truth FCB and speed profile (module docstring).

    The fan's edge interval is the linearised one (:meth:`StreamTubeFit.edge_interval`) or,
    with ``fan_bootstrap`` resamples, the percentile bootstrap over markers
    (:func:`~analysis.methods.intervals.bootstrap_interval`; each resample's fan fitted as the
    estimate is, from its own kinematic start: about 1.3 s a refit on the tiny scenario, so it
    is asked for, not the default. A warm start from the estimate's streamlines was tried and
    was slower, 7 s a refit: a resample's optimum lies far from it in the fan's outer tubes).

    Parameters
    ----------
    table : the synthetic experiment (:func:`analysis.validation.synthetic.synthetic_table`)
    log : its run's log, the truth
    n_tubes : the tubes in the fan
    fan_bootstrap : bootstrap resamples for the fan's interval (0: the linearised interval)
    tube_mean, planar_shares : the fan's average across a tube and its tubes' flux shares
        (:func:`fit_stream_tubes`)
    degree : None, the fan free at every level (the scorecard's); ``D``, a shaped fan
        (:func:`fit_stream_tubes`'s ``degree``; ``benchmarks/fan_shapes.py``)

    Returns
    -------
    InverseScore
    """
    e = table.experiment
    discharge = discharge_of(e)
    rate = _window_rate(log, discharge, float(e.discharge_rate_m3_s))
    kw = dict(n_tubes=n_tubes, tube_mean=tube_mean, planar_shares=planar_shares, degree=degree)

    def fan_of(t: ResidenceTable):  # the discharge and rate built once, as before fan_fit
        return fan_fit(t, log, discharge=discharge, rate_m3_s=rate, **kw)

    try:
        fan = fan_of(table)
    except StreamTubeError as exc:
        return InverseScore(error=str(exc))
    if fan_bootstrap > 0:
        interval = bootstrap_interval(
            fan_of,
            table,
            n_boot=fan_bootstrap,
            errors=(ValueError, StreamTubeError),
            estimate=fan,
        )
    else:
        interval = fan.edge_interval()
    d = particle_diameter(log)
    truth = fcb_truth_at_levels(log, fan.z_m)
    edges = fcb_errors(
        BranchEstimates(fan.fcb_m), truth, fan.z_m, d, log.geometry["width_m"] / 2, interval
    )
    # the profile a third of the way up the levels: inside the bed through the whole window
    # (higher levels may be reached by the falling surface at the walls)
    k = len(fan.z_m) // 3
    out = {
        "converged": fan.converged,
        "cost": float(fan.result.cost),
        "fcb": edges,
        "rate_m3_s": rate,
        "z_profile_m": float(fan.z_m[k]),
        "speed_m_s": fan.speed_m_s[k],
        "mid_m": fan.mid_m[k],
    }
    if log.fields:
        out |= _speed_scores(fan.speed_m_s[k], speed_profile_truth(log, fan.z_m[k], fan.mid_m[k]))
    return InverseScore(**out)


def _speed_scores(speed_m_s, w) -> dict:
    """The fan's speeds [m/s] against the truth's ``w`` at the tubes' middles [m/s]: the
    :class:`~analysis.validation.records.InverseScore` speed fields."""
    # RMS difference over the tubes, relative to the truth's largest speed there (a ratio per
    # tube would blow up in the slow outer tubes)
    peak = float(np.max(w)) if len(w) else 0.0
    v = np.asarray(speed_m_s, float)
    J = len(v)
    core = slice(J // 4, J - J // 4)  # the central half of the tubes
    # a tube squeezed to zero width has an unbounded speed: the fan is degenerate there, and
    # its RMS would say nothing but that (reported as such, not averaged)
    degenerate = bool(peak > 0 and not np.all(np.abs(v) < DEGENERATE_SPEED * peak))

    def rel(sl):
        if peak <= 0 or degenerate:
            return math.nan
        return float(np.sqrt(np.mean((v[sl] - w[sl]) ** 2))) / peak

    return {
        "speed_truth_m_s": w,
        "degenerate": degenerate,
        "speed_rel_rms": rel(slice(None)),
        "speed_rel_rms_core": rel(core),
    }


def score_inverse_early(
    table: ResidenceTable, log: RunLog, dilation: float, shares=(0.05, 0.10)
) -> EarlyScores:
    """The thesis's time-dependent FCB at early times against the truth (module docstring).

    Parameters
    ----------
    table : the synthetic experiment (:func:`analysis.validation.synthetic.synthetic_table`)
    log : its run's log, the truth
    dilation : psi, the inferred one (or the truth's) [-]
    shares : the times, as shares of the discharge [-]

    Returns
    -------
    EarlyScores
    """
    from analysis.inverse.planar_fcb import planar_fcb_at_time
    from analysis.inverse.single_path import InverseError
    from analysis.validation.truth_extract import frame_at

    geom = geometry_of(table)
    e = table.experiment
    if e.angle_of_repose_deg is None:
        return EarlyScores(
            error="no angle of repose recorded (no dead zone): the crater is undefined"
        )
    T = e.discharge_time_s
    discharge = discharge_of(e)
    field = ResidenceField.from_table(table, T)
    d = particle_diameter(log)
    axis = log.geometry["outlet_centre_m"]
    out = {}
    for share in shares:
        t = share * T
        surf = min(log.surface, key=lambda s_: abs(s_["t_s"] - t))
        xs, zs = np.asarray(surf["x_m"], float) - axis, np.asarray(surf["z_m"], float)
        ok = np.isfinite(xs) & np.isfinite(zs)
        q_cone = geom.displaced_volume(xs[ok], zs[ok], e.fill_height_m)
        apex = float(np.min(zs[ok])) if ok.any() else e.fill_height_m
        levels = field.z_m[field.z_m < apex - 1e-9]
        key = f"{int(round(100 * share))}%"
        if len(levels) < 2:
            out[key] = EarlyScore(t_s=t, error="fewer than two levels below the crater")
            continue
        try:
            fcb = planar_fcb_at_time(
                geom,
                field,
                levels[::-1],
                q_exit=float(discharge.volume_at(t)),
                discharge=discharge,
                q_cone=q_cone,
                dilation=dilation,
                fill_height_m=e.fill_height_m,
                repose_deg=e.angle_of_repose_deg,
            )
        except InverseError as exc:
            out[key] = EarlyScore(t_s=t, error=str(exc))
            continue
        z = fcb.left.z_m[:-1]
        truth = fcb_truth_at_levels(log, z, frames=[frame_at(log, t)])
        res = BranchEstimates(
            {"left": np.abs(fcb.left.r_m[:-1]), "right": np.abs(fcb.right.r_m[:-1])}
        )
        out[key] = EarlyScore(
            t_s=t,
            fraction=fcb.fraction,
            dq=fcb.dq,
            z_m=z,
            fcb=fcb_errors(res, truth, z, d, log.geometry["width_m"] / 2),
        )
    return EarlyScores(at=out)


def score_run(
    table: ResidenceTable,
    log: RunLog,
    pooled: ResidenceTable | PooledCovPeak | None = None,
    fan_bootstrap: int = 0,
) -> RunScore:
    """Every score of one synthetic experiment (module docstring).

    Parameters
    ----------
    table : the synthetic experiment (:func:`analysis.validation.synthetic.synthetic_table`)
    log : its run's log, the truth
    pooled : all repeats' experiments, or their :func:`pooled_cov_peak`, for the CoV peak
    fan_bootstrap : bootstrap resamples for the stream-tube fan's interval (:func:`score_inverse`)

    Returns
    -------
    RunScore
        with ``table`` kept
    """
    dil = score_dilation(table, log)
    return RunScore(
        fcb=score_fcb_methods(table, log, pooled),
        dilation=dil,
        kinematic=score_kinematic(table, log),
        inverse=score_inverse(table, log, fan_bootstrap=fan_bootstrap),
        inverse_early=score_inverse_early(table, log, dil.for_early_fcb),
        table=table,
    )
