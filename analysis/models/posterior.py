"""Bayesian inversion of the engineering model (issue 14 item 3): the posterior of the
kinematic constant, its growth with height, the top flow layer and the model's discrepancy,
given the residence times of an experiment.

**Model.** Each recorded marker ``i`` left at ``t_i = T_i(theta) + e_i``, ``T_i`` the engineering
model's residence time (:func:`analysis.models.engineering_model.predict`) and ``e_i`` normal with
variance ``sigma_t^2 + sigma_d^2``:

- ``sigma_t`` [s], the *measurement* noise, is given, not fitted: the timing of one marker (the
  thesis's stop watch, stopped and restarted at each marker's exit, §3.3.5; a synthetic
  experiment's ``timing_sd_s``);
- ``sigma_d`` [s], the *model discrepancy*, is fitted: what the engineering model cannot
  reproduce (the FCB's shape, the real top layer, the bed's heterogeneity). It is the larger of
  the two on every data set here, which is the point: a posterior that took the model as exact
  would be far too narrow.

A marker that never left (the feeding zone's last material, recorded blank) is *censored*: its
likelihood is the probability ``P(T_i + e_i > T_end)``, a predicted non-exit counting as 1.
Where a blank may also be a marker that left unseen (Test PCB, §4.4), ``censored=False`` drops
the blanks instead. A parameter set under which the model keeps a marker that the experiment
saw leave has probability 0 by default (``kept_recorded="impossible"``), or, with
``kept_recorded="at_end"``, the marker counts as predicted to leave at the end of the
discharge, as the least-squares fit counts it. The second is for data whose stagnant zone the
model's crater does not reproduce: on the tiny scenario's synthetic experiments every
parameter set kept some recorded marker, so the strict form had probability 0 everywhere and
the chain never moved (acceptance 0.00, measured).

**Parameters and priors** (flat in the sampled variables, inside the bounds):

- ``B0_m`` [m], the kinematic constant at the floor, log-uniform on ``B0_BOUNDS_M``;
- ``B_growth_per_m`` [1/m], ``g`` in ``B(z) = B0 (1 + g z)`` (Choi, Kudrolli and Bazant 2005
  measured the diffusion length to grow with height), uniform on ``[0, 10 / H]``; ``g = 0`` is
  the thesis's constant B (``vary_B=False`` keeps it there);
- ``top_layer_m`` [m], ``h_t``, uniform on ``[0, H / 2]`` (``fit_top_layer=False`` fixes it);
- ``discrepancy_s`` [s], log-uniform on ``[1e-3, 1] x T_end``.

**Sampler.** emcee's affine-invariant ensemble (Goodman and Weare 2010; Foreman-Mackey et al.
2013), seeded, its walkers started in a small ball around the least-squares fit of
:func:`analysis.models.kinematic_fit.fit_engineering_model`. The first ``burn`` steps are dropped;
the integrated autocorrelation time is reported with the chain so a short chain shows itself.

**The FCB band.** :func:`fcb_band` draws posterior samples and evaluates a model FCB
(:mod:`analysis.models.kinematic_fcb`) for each, giving a median and a central interval per
level and branch.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.special import log_ndtr

from analysis.core.geometry import geometry_of
from analysis.core.tracer_groups import check_usable
from analysis.models import kinematic_fcb
from analysis.models.engineering_model import predict
from analysis.models.kinematic_fit import fit_engineering_model, model_inputs
from silo_io.residence_table import ResidenceTable

#: Prior range of the kinematic constant at the floor [m] (log-uniform).
B0_BOUNDS_M = (2e-4, 0.1)
#: The thesis's stop-watch timing of one marker [s] (§3.3.5: the watch stopped and restarted
#: at each exit by hand; a reaction time at each end).
THESIS_TIMING_SD_S = 0.5
PARAMETERS = ("B0_m", "B_growth_per_m", "top_layer_m", "discrepancy_s")
#: Path-integration tolerance of the likelihood's model times (the fits use 1e-5): a time
#: moves by ~1e-4 of itself, far below any timing noise, and a chain runs 40 % faster.
LIKELIHOOD_RTOL = 1e-4


@dataclass(frozen=True)
class Interval:
    """A posterior summary: ``median`` and the central ``level`` interval ``[lo, hi]``."""

    median: float
    lo: float
    hi: float
    level: float


@dataclass(frozen=True)
class KinematicPosterior:
    """Posterior samples of the engineering model's parameters.

    Attributes
    ----------
    names : the sampled parameters, of :data:`PARAMETERS` (fixed ones are left out)
    samples : (n, p) draws after burn-in, in the parameters' units ([m], [1/m], [m], [s])
    log_prob : (n,) log posterior of each draw
    fixed : the parameters held fixed and their values
    acceptance_fraction : mean acceptance of the walkers (0.2-0.5 is healthy)
    autocorr_steps : (p,) integrated autocorrelation time [steps]; NaN where the chain is too
        short to estimate it (fewer than 50 of them)
    steps, burn, walkers : the chain's size
    timing_sd_s : the measurement noise assumed [s]
    n_recorded, n_censored : markers with a time, and never-left (censored) ones
    map_theta : the draw with the highest posterior
    """

    names: tuple[str, ...]
    samples: np.ndarray
    log_prob: np.ndarray
    fixed: dict
    acceptance_fraction: float
    autocorr_steps: np.ndarray
    steps: int
    burn: int
    walkers: int
    timing_sd_s: float
    n_recorded: int
    n_censored: int
    map_theta: np.ndarray

    def values(self, name: str) -> np.ndarray:
        """Draws of one parameter.

        Parameters
        ----------
        name : ``B0_m``, ``B_growth_per_m``, ``top_layer_m`` or ``discrepancy_s``

        Returns
        -------
        numpy.ndarray
            the draws in the parameter's unit (a fixed parameter repeated)
        """
        if name in self.names:
            return self.samples[:, self.names.index(name)]
        return np.full(len(self.samples), float(self.fixed[name]))

    def interval(self, name: str, level: float = 0.9) -> Interval:
        """The central interval of one parameter (B at a height: :meth:`B_interval`).

        Parameters
        ----------
        name : the parameter (:meth:`values`)
        level : the interval's probability [-]

        Returns
        -------
        Interval
            median and bounds in the parameter's unit
        """
        v = self.values(name)
        lo, med, hi = np.quantile(v, [(1 - level) / 2, 0.5, (1 + level) / 2])
        return Interval(float(med), float(lo), float(hi), level)

    def B_interval(self, z_m: float, level: float = 0.9) -> Interval:
        """The central interval of ``B(z) = B0 (1 + g z)`` at a height.

        Parameters
        ----------
        z_m : the height [m]
        level : the interval's probability [-]

        Returns
        -------
        Interval
            [m]
        """
        v = self.values("B0_m") * (1 + self.values("B_growth_per_m") * z_m)
        lo, med, hi = np.quantile(v, [(1 - level) / 2, 0.5, (1 + level) / 2])
        return Interval(float(med), float(lo), float(hi), level)


class _LogPosterior:
    """log p(theta | data) for the sampled variables ``x`` (log B0, g, h_t, log sigma_d; the
    fixed ones left out). A class, not a closure: emcee calls it ~10^4 times and the model's
    inputs are built once."""

    def __init__(self, table, geometry, inputs, timing_sd_s, free, fixed, at_end=False):
        self.at_end = at_end
        H, T = inputs.fill_height_m, inputs.discharge.t_end_s
        self.geometry, self.inputs, self.free, self.fixed = geometry, inputs, free, fixed
        ok = (table.z_m > 0) & (table.z_m <= H)
        self.s0, self.z0 = table.offset_m[ok], table.z_m[ok]
        self.t = table.residence_s[ok]
        self.rec = np.isfinite(self.t)
        self.T_end, self.var_t = T, timing_sd_s**2
        lo_x = {"B0_m": math.log(B0_BOUNDS_M[0]), "B_growth_per_m": 0.0, "top_layer_m": 0.0}
        hi_x = {"B0_m": math.log(B0_BOUNDS_M[1]), "B_growth_per_m": 10.0 / H}
        hi_x["top_layer_m"] = H / 2
        lo_x["discrepancy_s"], hi_x["discrepancy_s"] = math.log(1e-3 * T), math.log(T)
        self.lo = np.array([lo_x[n] for n in free])
        self.hi = np.array([hi_x[n] for n in free])

    def theta(self, x) -> dict:
        th = dict(self.fixed) | dict(zip(self.free, np.asarray(x, float)))
        for n in ("B0_m", "discrepancy_s"):
            if n in self.free:
                th[n] = math.exp(th[n])
        return th

    def __call__(self, x) -> float:
        x = np.asarray(x, float)
        if np.any(x < self.lo) or np.any(x > self.hi):
            return -math.inf
        th = self.theta(x)
        g = th["B_growth_per_m"]
        p = predict(
            self.geometry,
            self.s0,
            self.z0,
            B_m=th["B0_m"],
            top_layer_m=th["top_layer_m"],
            B_height_m=1.0 / g if g > 0 else math.inf,
            rtol=LIKELIHOOD_RTOL,
            **vars(self.inputs),
        )
        T_pred = p.residence_s
        if not np.all(np.isfinite(T_pred[self.rec])):
            if not self.at_end:
                return -math.inf  # the model keeps a marker the experiment saw leave
            T_pred = np.where(np.isfinite(T_pred) | ~self.rec, T_pred, self.T_end)
        var = self.var_t + th["discrepancy_s"] ** 2
        r = self.t[self.rec] - T_pred[self.rec]
        ll = -0.5 * float(np.sum(r * r)) / var - 0.5 * len(r) * math.log(2 * math.pi * var)
        cens = T_pred[~self.rec]
        # P(T_pred + e > T_end); a predicted non-exit has probability 1
        z = (np.where(np.isfinite(cens), cens, 1e12) - self.T_end) / math.sqrt(var)
        return ll + float(np.sum(log_ndtr(z)))


def sample_kinematic_posterior(
    table: ResidenceTable,
    geometry=None,
    *,
    timing_sd_s: float,
    vary_B: bool = True,
    fit_top_layer: bool = True,
    top_layer_m: float = 0.1,
    walkers: int = 16,
    steps: int = 600,
    burn: int = 200,
    seed: int = 1,
    rate=None,
    censored: bool = True,
    kept_recorded: str = "impossible",
    progress: bool | str = False,
) -> KinematicPosterior:
    """Sample the engineering model's posterior (module docstring) for one table.

    Parameters
    ----------
    table : residence times with an ``experiment`` header (H, beta, rate, discharge time)
    geometry : its geometry (default: from the header)
    timing_sd_s : measurement noise of one marker's time [s] (the thesis's:
        :data:`THESIS_TIMING_SD_S`)
    vary_B : sample the growth of B with height (else B is constant, ``g = 0``)
    fit_top_layer : sample ``h_t`` (else it is fixed)
    top_layer_m : the fixed ``h_t`` when it is not sampled [m]
    walkers, steps, burn : the ensemble's size, its length and the steps dropped
    seed : the sampler's seed (same seed, same chain)
    rate : a discharge rate override, as for the least-squares fit (e.g. Eq. (6.4))
    censored : a blank time means the marker never left (the likelihood's censored term);
        False where a blank may be a marker that left unseen (Test PCB, §4.4): blanks dropped
    kept_recorded : a recorded marker the model keeps: ``"impossible"`` (probability 0) or
        ``"at_end"`` (predicted to leave at the end; module docstring)
    progress : True: emcee's progress bar; ``"log"``: a line every 50 steps; False: quiet

    Returns
    -------
    KinematicPosterior
    """
    import emcee  # the sampler; only this function needs it

    check_usable(table, "Bayesian kinematic inversion")
    if timing_sd_s < 0:
        raise ValueError(f"timing_sd_s: expected a standard deviation >= 0 [s], got {timing_sd_s}")
    if burn >= steps:
        raise ValueError(f"burn: expected fewer burn-in steps than steps ({steps}), got {burn}")
    geometry = geometry or geometry_of(table)
    inputs = model_inputs(table, rate)
    if not censored:
        table = table.select(np.isfinite(table.residence_s))
    free = ["B0_m"] + (["B_growth_per_m"] if vary_B else [])
    free += (["top_layer_m"] if fit_top_layer else []) + ["discrepancy_s"]
    fixed = {"B_growth_per_m": 0.0, "top_layer_m": top_layer_m}
    fixed = {k: v for k, v in fixed.items() if k not in free}
    if walkers < 2 * len(free):
        raise ValueError(
            f"walkers: expected at least {2 * len(free)} (2 x parameters), got {walkers}"
        )
    if kept_recorded not in ("impossible", "at_end"):
        raise ValueError(f"kept_recorded: expected impossible or at_end, got {kept_recorded!r}")
    post = _LogPosterior(
        table, geometry, inputs, timing_sd_s, tuple(free), fixed, kept_recorded == "at_end"
    )
    x0 = _start(table, geometry, inputs, rate, free, fixed, post)
    rng = np.random.default_rng(seed)
    width = np.minimum(0.02 * (post.hi - post.lo), 0.05)
    start = np.clip(x0 + width * rng.standard_normal((walkers, len(free))), post.lo, post.hi)
    sampler = emcee.EnsembleSampler(walkers, len(free), post)
    sampler.random_state = np.random.RandomState(seed).get_state()
    _run_chain(sampler, start, steps, progress)
    return _posterior_of(sampler, post, burn, timing_sd_s)


def _run_chain(sampler, start, steps: int, progress) -> None:
    # emcee compares the log posteriors of a proposal and its walker; two -inf (a marker the
    # model keeps, both times) give inf - inf: a NaN that emcee rejects, and a warning a step.
    # Silenced for the chain only, not for the caller's process.
    with warnings.catch_warnings():
        warnings.filterwarnings(
            "ignore", "invalid value encountered in scalar subtract", RuntimeWarning, "emcee"
        )
        if progress == "log":  # short periodic lines for a log file
            for i, _ in enumerate(sampler.sample(start, iterations=steps), 1):
                if i % 50 == 0 or i == steps:
                    acc = float(np.mean(sampler.acceptance_fraction))
                    print(f"posterior: step {i}/{steps}, acceptance {acc:.2f}", flush=True)
        else:
            sampler.run_mcmc(start, steps, progress=bool(progress))


def _posterior_of(sampler, post: _LogPosterior, burn: int, timing_sd_s: float):
    """The finished chain as a :class:`KinematicPosterior`, in physical units."""
    import emcee

    chain = sampler.get_chain(discard=burn, flat=True)
    lp = sampler.get_log_prob(discard=burn, flat=True)
    try:
        tau = sampler.get_autocorr_time(discard=burn, quiet=True)
    except emcee.autocorr.AutocorrError:
        tau = np.full(len(post.free), np.nan)
    phys = np.array([[post.theta(x)[n] for n in post.free] for x in chain])
    return KinematicPosterior(
        names=tuple(post.free),
        samples=phys,
        log_prob=lp,
        fixed=post.fixed,
        acceptance_fraction=float(np.mean(sampler.acceptance_fraction)),
        autocorr_steps=np.asarray(tau, float),
        steps=sampler.iteration,
        burn=burn,
        walkers=sampler.nwalkers,
        timing_sd_s=float(timing_sd_s),
        n_recorded=int(post.rec.sum()),
        n_censored=int((~post.rec).sum()),
        map_theta=phys[int(np.argmax(lp))],
    )


def _start(table, geometry, inputs, rate, free, fixed, post) -> np.ndarray:
    """The walkers' centre: the least-squares fit (B, h_t), g = 0, sigma_d = its RMS."""
    kw = {} if "top_layer_m" in free else {"fit_top_layer": False}
    kw |= {"top_layer0_m": fixed["top_layer_m"]} if "top_layer_m" in fixed else {}
    params, _ = fit_engineering_model(table, geometry, rate=rate, **kw)
    x = {
        "B0_m": math.log(params["B_m"]),
        "B_growth_per_m": 0.5 / inputs.fill_height_m,
        "top_layer_m": params["top_layer_m"],
        "discrepancy_s": math.log(max(params["rms_s"], 1e-2 * post.T_end)),
    }
    return np.clip(np.array([x[n] for n in free]), post.lo, post.hi)


@dataclass(frozen=True)
class FcbBand:
    """A model FCB's posterior band per branch: ``z_m`` (K,) levels [m]; ``median``, ``lo``,
    ``hi``: {branch: (K,) offsets [m]}, NaN at a level where no draw has a boundary (the
    flow fills the silo there by that definition); ``definition`` and ``level``; ``draws``
    used."""

    z_m: np.ndarray
    median: dict
    lo: dict
    hi: dict
    definition: str
    level: float
    draws: int


def fcb_band(
    posterior: KinematicPosterior,
    geometry,
    z_levels_m,
    rate: float,
    *,
    definition: str = "centre_line_fraction",
    draws: int = 200,
    level: float = 0.9,
    seed: int = 1,
) -> FcbBand:
    """The posterior band of a model FCB, B's uncertainty carried to the boundary (both
    definitions depend on B alone).

    Parameters
    ----------
    posterior : the posterior
    geometry : the silo
    z_levels_m : heights [m]
    rate : the geometry's discharge rate [m^3/s; planar m^2/s]
    definition : ``"centre_line_fraction"`` (1 % of the axis speed, Watson and Rotter) or
        ``"flux_streamline"`` (99 % of the flow, Tuzun and Nedderman)
        (:mod:`analysis.models.kinematic_fcb`)
    draws : posterior draws evaluated
    level : the band's probability [-]
    seed : which draws (deterministic)

    Returns
    -------
    FcbBand
        median and band offsets [m] per branch at each height
    """
    fn = {
        "centre_line_fraction": kinematic_fcb.fcb_centre_line_fraction,
        "flux_streamline": kinematic_fcb.fcb_flux_streamline,
    }.get(definition)
    if fn is None:
        raise ValueError(
            f"definition: expected centre_line_fraction or flux_streamline, got {definition!r}"
        )
    z = np.asarray(z_levels_m, float)
    rng = np.random.default_rng(seed)
    pick = rng.choice(
        len(posterior.samples), size=min(draws, len(posterior.samples)), replace=False
    )
    B0, g = posterior.values("B0_m")[pick], posterior.values("B_growth_per_m")[pick]
    runs = [
        fn(geometry, z, rate, b, B_height_m=1 / gg if gg > 0 else math.inf) for b, gg in zip(B0, g)
    ]
    q = [(1 - level) / 2, 0.5, (1 + level) / 2]
    out = {}
    for name in runs[0]:
        with warnings.catch_warnings():  # a level where no draw has a boundary stays NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            out[name] = np.nanquantile(np.array([r[name] for r in runs]), q, axis=0)
    return FcbBand(
        z,
        {k: v[1] for k, v in out.items()},
        {k: v[0] for k, v in out.items()},
        {k: v[2] for k, v in out.items()},
        definition,
        level,
        len(pick),
    )
