"""The scoreboard's records (SPEC section 8): what :mod:`analysis.validation.scorecard` returns
for one synthetic experiment.

One dataclass a score, fields with units in brackets; mappings inside them are keyed by data
(a method's name, a truth definition of :data:`silo_io.mcap_contract.FCB_DEFINITIONS`, a
branch ``"left"``/``"right"``, an early time ``"5%"``). A score that could not be computed
carries its reason in ``error`` and NaN (or None) in the numbers. They serialise to the
scorecard JSON with :func:`silo_io.mcap_contract.jsonable` (NaN as null), field for field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from analysis.methods.dilation import DilationEstimate
from silo_io.residence_table import ResidenceTable

if TYPE_CHECKING:  # the annotation only: posterior_score is imported when a posterior is asked for
    from analysis.validation.posterior_score import PosteriorScore

NAN = math.nan


@dataclass(frozen=True)
class FcbError:
    """One FCB method's result against one truth definition, on one run.

    Attributes
    ----------
    error_m : (n,) ``|estimate| - |truth|`` per level and side [m] (> 0: too far out; NaN
        where the method or the truth gives none), branches concatenated in the result's order
    estimate_m : (n,) ``|estimate|``, the distance from the outlet axis [m]
    z_m : (n,) the level heights of those entries [m]
    side : (n,) ``"left"`` or ``"right"`` of each entry
    rms_d, rms_half_width : RMS of the finite errors [particle diameters], [half widths]
    bias_d : their mean [particle diameters]
    answered : share of level-sides with an estimate [-]
    interval : the stated interval's name (:attr:`analysis.methods.intervals.FcbInterval.how`),
        None if the method states none
    covered, covered_n : level-sides whose truth lies inside the interval, of those with both
    coverage : ``covered / covered_n`` [-]
    interval_width_d : the interval's mean width [particle diameters]
    """

    error_m: np.ndarray
    estimate_m: np.ndarray
    z_m: np.ndarray
    side: list
    rms_d: float
    rms_half_width: float
    bias_d: float
    answered: float
    interval: str | None
    covered: int
    covered_n: int
    coverage: float
    interval_width_d: float


@dataclass(frozen=True)
class FcbScores:
    """The FCB methods on one run.

    Attributes
    ----------
    methods : method name -> truth definition -> :class:`FcbError`
    truth : truth definition -> branch -> (n_levels,) truth offsets from the axis [m]
    z_m : (n_levels,) the run's level heights [m]
    diameter_m : the particle diameter, the unit of the errors [m]
    half_width_m : the silo's half width [m]
    sweep_truth : the truth at every threshold of the sweep (:mod:`silo_io.fcb_definitions`):
        definition name -> branch -> (n_levels,) offsets [m]; empty for a log without it.
        :mod:`analysis.validation.thresholds` scores every method against it.
    """

    methods: dict
    truth: dict
    z_m: np.ndarray
    diameter_m: float
    half_width_m: float
    sweep_truth: dict = field(default_factory=dict)


@dataclass(frozen=True)
class DilationScore:
    """Dilation Eq. (3.11) from the inverted-V FCB and the surface, against the truth.

    Attributes
    ----------
    t_s : the moment it is read at, the middle of the fully developed window [s]
    truth : the simulator's flowing-zone dilation [-]
    inferred : the inferred dilation psi [-] (NaN if the FCB or the surface gave none)
    error : ``inferred - truth`` [-]
    estimate : the volumes it came from (None if it failed)
    """

    t_s: float
    truth: float
    inferred: float = NAN
    error: float = NAN
    estimate: DilationEstimate | None = None

    @property
    def for_early_fcb(self) -> float:
        """The dilation the planar early-time FCB is given
        (:func:`~analysis.validation.scorecard.score_inverse_early`): the inferred one where it
        is a positive number, else the truth's (0 where that is not a number either) [-]."""
        psi = self.inferred if np.isfinite(self.inferred) and self.inferred > 0 else self.truth
        return float(np.nan_to_num(psi))


@dataclass(frozen=True)
class KinematicScore:
    """B from the tracers against the simulator's, and the engineering model's misfit.

    Attributes
    ----------
    B_truth_m : B measured in the simulated velocity field [m]
    B_fit_m, B_fit_ci95_m : the engineering-model fit's B and its 95 % half width [m]
        (least squares, Student's t on the residual scatter: ``kinematic_fit._intervals``)
    top_layer_m : the fit's top-layer thickness ``h_t`` [m]
    rms_s : the model's residence-time RMS [s]; ``rms_share`` the same over the discharge [-]
    B_centre_line_m, B_centre_line_ci95_m : B by the centre-line method and its 95 % half
        width [m] (the same construction)
    B_fit_rel_error, B_centre_line_rel_error : ``B / B_truth - 1`` [-]
    fit_error, centre_line_error : why a fit failed (None if it did not)
    """

    B_truth_m: float
    B_fit_m: float = NAN
    B_fit_ci95_m: float = NAN
    top_layer_m: float = NAN
    rms_s: float = NAN
    rms_share: float = NAN
    B_centre_line_m: float = NAN
    B_centre_line_ci95_m: float = NAN
    B_fit_rel_error: float = NAN
    B_centre_line_rel_error: float = NAN
    fit_error: str | None = None
    centre_line_error: str | None = None


@dataclass(frozen=True)
class InverseScore:
    """The stream-tube fan against the truth FCB and speed profile.

    Attributes
    ----------
    error : why the fan could not be fitted (None if it was; then the rest is empty)
    converged : whether the fit converged
    cost : the fit's final cost, half the sum of its squared relative residuals and
        penalties [-] (two fits of one experiment that stop at other costs stopped at other
        points: ``benchmarks/fan_jitter.py``)
    fcb : truth definition -> :class:`FcbError` of the fan's edges
    rate_m3_s : the rate the fan was fitted at, the window's mean [m^2/s in a planar silo]
    z_profile_m : the height of the speed profile [m]
    speed_m_s, mid_m : the tubes' speeds [m/s] and middles (offsets from the axis) [m] there
    speed_truth_m_s : the truth's speed at those middles [m/s] (None without fields)
    degenerate : whether a tube is faster than ``DEGENERATE_SPEED`` times the truth's peak
    speed_rel_rms, speed_rel_rms_core : RMS speed difference over all tubes and over the
        central half, over the truth's peak speed [-]
    """

    error: str | None = None
    converged: bool = False
    cost: float = NAN
    fcb: dict = field(default_factory=dict)
    rate_m3_s: float = NAN
    z_profile_m: float = NAN
    speed_m_s: np.ndarray | None = None
    mid_m: np.ndarray | None = None
    speed_truth_m_s: np.ndarray | None = None
    degenerate: bool = False
    speed_rel_rms: float = NAN
    speed_rel_rms_core: float = NAN


@dataclass(frozen=True)
class EarlyScore:
    """The thesis's time-dependent FCB at one early time against the truth of that moment.

    Attributes
    ----------
    t_s : the time [s]
    error : why there is none (None if there is)
    fraction, dq : the planar FCB's solution (:class:`analysis.inverse.planar_fcb.PlanarFcb`)
    z_m : the heights of its points [m]
    fcb : truth definition -> :class:`FcbError`
    """

    t_s: float
    error: str | None = None
    fraction: float = NAN
    dq: float = NAN
    z_m: np.ndarray | None = None
    fcb: dict = field(default_factory=dict)


@dataclass(frozen=True)
class EarlyScores:
    """The early-time FCBs of one run: ``at`` share label (``"5%"``) -> :class:`EarlyScore`;
    ``error`` why there are none at all (no dead zone, so no crater)."""

    at: dict = field(default_factory=dict)
    error: str | None = None


@dataclass(frozen=True)
class RunScore:
    """Every score of one synthetic experiment (:func:`analysis.validation.scorecard.score_run`).

    On an adaptive or dense template only ``fcb`` is scored; the rest is None. ``table`` is the
    experiment scored (kept out of the JSON: it is in the run's directory); ``posterior`` the
    Bayesian inversion's (:class:`analysis.validation.posterior_score.PosteriorScore`) when
    asked for.
    """

    fcb: FcbScores
    dilation: DilationScore | None = None
    kinematic: KinematicScore | None = None
    inverse: InverseScore | None = None
    inverse_early: EarlyScores | None = None
    posterior: PosteriorScore | None = None
    table: ResidenceTable | None = None

    def to_dict(self) -> dict[str, Any]:
        """The run's entry of the scorecard JSON.

        Returns
        -------
        dict
            every field but ``table`` (written by :func:`silo_io.mcap_contract.jsonable`)
        """
        return {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "table"}


@dataclass(frozen=True)
class AdaptiveScores:
    """The runs after the pilot read on other templates (issue 14 item 5).

    Attributes
    ----------
    points : the adaptive template, ``(z_m, offset_m)`` (n,) arrays [m]
    scores : each run's :class:`RunScore` (FCB only) on the adaptive template
    dense : density factor -> each run's :class:`RunScore` on the uniform template that many
        times as dense as the standard one (empty if none was read)
    rotated : every other run as the pilot in turn: its run number (1-based, in run order)
        -> the other runs' :class:`RunScore` on its adaptive template, in run order (run 1's
        are ``scores``; empty if not read). A gain that holds for one pilot only is the
        pilot's luck, not the design's
    """

    points: tuple
    scores: list
    dense: dict = field(default_factory=dict)
    rotated: dict = field(default_factory=dict)
