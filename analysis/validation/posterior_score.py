"""The Bayesian kinematic inversion on a synthetic experiment, scored against the truth (issue
14 items 3-4): does its 90 % band hold the simulator's B(z), and does the model FCB's band hold
the truth FCB?

The posterior is :func:`analysis.models.posterior.sample_kinematic_posterior` with B growing
with height, ``B(z) = B0 (1 + g z)``, and ``h_t`` free, the timing noise the measurement
model's (a perfect clock: 0, the discrepancy term carries the model's error), and a recorded
marker that the model keeps counted as leaving at the end (``kept_recorded="at_end"``: the
simulator's dead zone is not the model's crater, and the strict form had probability 0 for
every parameter set on the tiny scenario's experiments).

Truth and coverage:

- **B(z)**: the simulator's B per field row, regressed from its time-averaged velocity field
  (:func:`dem.truth.kinematic_constant`, the summary's ``kinematic_B``), on the rows where the
  regression resolves it (``|B| > 2`` stderr, as :func:`~analysis.validation.truth_extract.B_truth`)
  between the lowest and the highest marker level; a row is covered when its B lies in the
  posterior's 90 % band of ``B(z)`` at its height.
- **FCB**: the posterior band of the 1 %-of-the-axis-speed FCB (Watson and Rotter's
  definition, :func:`analysis.models.posterior.fcb_band`) against the truth's
  ``relative_speed`` FCB (the same 1 % rule on the simulator's field) at the marker levels,
  each side; covered when the truth's offset lies in the band.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.core.geometry import geometry_of
from analysis.core.tracer_groups import level_heights
from analysis.models.kinematic_fit import FitError
from analysis.models.posterior import Interval, fcb_band, sample_kinematic_posterior
from analysis.validation.truth_extract import fcb_truth_at_levels, resolved_B_rows
from silo_io.residence_table import ResidenceTable
from silo_io.run_log import RunLog


@dataclass(frozen=True)
class BRows:
    """The truth B(z) rows a posterior is scored on: heights ``z_m`` [m], the simulator's B
    ``truth_m`` [m] and the posterior's 90 % band ``lo_m``, ``hi_m`` [m] there."""

    z_m: np.ndarray
    truth_m: np.ndarray
    lo_m: np.ndarray
    hi_m: np.ndarray


@dataclass(frozen=True)
class PosteriorScore:
    """The Bayesian inversion's 90 % intervals on one synthetic experiment and their coverage
    of the truth (module docstring).

    Attributes
    ----------
    error : why the model could not be sampled (None if it was; then the rest is empty)
    acceptance : the walkers' mean acceptance fraction [-]
    steps, walkers : the chain's length and width
    B0_m, B_growth_per_m, top_layer_m, discrepancy_s : each parameter's
        :class:`~analysis.models.posterior.Interval` (median and 90 % band) [m, 1/m, m, s]
    B_rows : the truth rows and the posterior's band at each (:class:`BRows`)
    B_covered, B_n : truth B rows inside the band, of those scored
    fcb_covered, fcb_n : truth FCB level-sides inside the FCB band, of those scored
    """

    error: str | None = None
    acceptance: float = math.nan
    steps: int = 0
    walkers: int = 0
    B0_m: Interval | None = None
    B_growth_per_m: Interval | None = None
    top_layer_m: Interval | None = None
    discrepancy_s: Interval | None = None
    B_rows: BRows | None = None
    B_covered: int = 0
    B_n: int = 0
    fcb_covered: int = 0
    fcb_n: int = 0


#: The chain of a scored posterior: shorter than the thesis report's (12 x 400) to keep a
#: synthetic experiment's score to minutes; ``score_posterior`` takes others.
WALKERS, STEPS, BURN = 12, 300, 100
LEVEL = 0.9


def score_posterior(
    table: ResidenceTable,
    log: RunLog,
    *,
    timing_sd_s: float = 0.0,
    walkers: int = WALKERS,
    steps: int = STEPS,
    burn: int = BURN,
    seed: int = 1,
) -> PosteriorScore:
    """The posterior's intervals on one synthetic experiment and their coverage of the truth
    (module docstring).

    Parameters
    ----------
    table : the synthetic experiment
    log : its run's log (the truth)
    timing_sd_s : the measurement model's timing error [s]
    walkers, steps, burn : the emcee chain
    seed : the chain's seed

    Returns
    -------
    PosteriorScore
        with ``error`` set when the model cannot be fitted
    """
    try:
        post = sample_kinematic_posterior(
            table,
            timing_sd_s=timing_sd_s,
            vary_B=True,
            walkers=walkers,
            steps=steps,
            burn=burn,
            seed=seed,
            kept_recorded="at_end",
        )
    except (FitError, ValueError) as exc:
        return PosteriorScore(error=str(exc))
    _, z_levels = level_heights(table)
    rows = _B_rows(post, log, float(np.min(z_levels)), float(np.max(z_levels)))
    inside = (rows.truth_m >= rows.lo_m) & (rows.truth_m <= rows.hi_m)
    fcb_covered, fcb_n = _fcb_coverage(post, table, log, z_levels)
    return PosteriorScore(
        # whether the chain moved: a posterior of a chain that did not mix is its start
        acceptance=post.acceptance_fraction,
        steps=steps,
        walkers=walkers,
        **{
            name: post.interval(name, LEVEL)
            for name in ("B0_m", "B_growth_per_m", "top_layer_m", "discrepancy_s")
        },
        B_rows=rows,
        B_covered=int(inside.sum()),
        B_n=len(rows.z_m),
        fcb_covered=fcb_covered,
        fcb_n=fcb_n,
    )


def _B_rows(post, log: RunLog, z_lo: float, z_hi: float) -> BRows:
    """The resolved truth B rows between the lowest and highest level, with the band."""
    z, B = resolved_B_rows(log)
    ok = (z >= z_lo) & (z <= z_hi)
    bands = [post.B_interval(float(zk), LEVEL) for zk in z[ok]]
    return BRows(
        z_m=z[ok],
        truth_m=B[ok],
        lo_m=np.array([iv.lo for iv in bands], float),
        hi_m=np.array([iv.hi for iv in bands], float),
    )


def _fcb_coverage(post, table: ResidenceTable, log: RunLog, levels: np.ndarray) -> tuple[int, int]:
    """Level-sides whose truth relative-speed FCB lies in the posterior FCB band, of those
    where both exist."""
    geom = geometry_of(table)
    # the 1 %-of-axis-speed boundary depends on B alone; the rate only scales the field
    band = fcb_band(post, geom, levels, table.experiment.discharge_rate_m3_s, level=LEVEL)
    truth = fcb_truth_at_levels(log, levels)["relative_speed"]
    covered = n = 0
    for side in ("left", "right"):
        t = np.abs(np.asarray(truth[side], float))
        lo, hi = np.abs(band.lo[side]), np.abs(band.hi[side])
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
        ok = np.isfinite(t) & np.isfinite(lo) & np.isfinite(hi)
        covered += int(((t >= lo) & (t <= hi) & ok).sum())
        n += int(ok.sum())
    return covered, n
