"""The work ``silo validate`` gives its Dask workers for one run: the cache entry's key
(:func:`run_key`) and simulation (:func:`simulate`, one writer per entry, an unfinished attempt
kept aside), its synthetic experiment (:func:`build_table`), its scores (:func:`score`, and the
pooled CoV peak's against it, :func:`score_pooled`) and its flow regime (:func:`regime_of`).
The orchestration is :mod:`silo.validation`."""

from __future__ import annotations

import hashlib
import json
import logging
import os
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from analysis.validation.synthetic import MeasurementModel

#: The project's packages (their code must be the same in the client and on every worker).
PACKAGES = ("analysis", "dem", "silo", "silo_io")


def _source_hash() -> str:
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for pkg in PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


#: A hash of the project's source files when this process loaded this module (a Dask worker:
#: with its first task): a worker loaded before a code change has another one.
CODE_VERSION = _source_hash()


class CodeChangedError(RuntimeError):
    """The project's source files changed after this process loaded its code
    (:func:`same_code`)."""


def same_code() -> None:
    """Refuse a task when the project's source files are no longer the ones this process
    loaded (:data:`CODE_VERSION`). A worker imports the analysis as its tasks need it, so a
    file edited while a validation runs would otherwise reach the later tasks alone and one
    scorecard would mix two versions of the code (seen in session 14: a worker loaded before
    an edit scored a run with the new fan interval). The client's check when it connects
    (:func:`silo.validation._refuse_stale_workers`) cannot see a change made after it. About
    6 ms (a hash of the packages' ``.py`` files).

    Raises
    ------
    CodeChangedError
        one line: both versions, and what to do
    """
    now = _source_hash()
    if now != CODE_VERSION:
        raise CodeChangedError(
            f"the project's files changed while this ran (loaded {CODE_VERSION}, now {now}); "
            "run it again: finished runs are reused"
        )


def code_version() -> str:
    """:data:`CODE_VERSION` of the process it runs in (``client.run`` on every worker).

    Returns
    -------
    str
    """
    return CODE_VERSION


#: Keys added after runs were cached, with the default that reproduces the earlier physics:
#: left out of the hash at that default, so a new key does not orphan every finished run.
HASH_OMIT_AT_DEFAULT = {
    ("material", "front_back_janssen_length_m"): 0.0,
    ("material", "cohesion_bond_number"): 0.0,
}


def run_key(scenario, seed: int) -> str:
    """A run's cache key, ``<name>-<hash>-seed<N>``: the hash of the resolved scenario (with its
    seed).

    Only what the simulation reads is hashed: not the file the scenario was read from
    (``source``), its ``description`` or the material's ``note``. The same scenario read from a
    shipped name, a path or a calibration point is then the same run (``silo calibrate``'s
    full-stage runs are the validation's runs of the scenario it ships), and a reworded
    description does not throw away finished runs; nor does a key added later, at the default
    that keeps the earlier physics (:data:`HASH_OMIT_AT_DEFAULT`).

    Parameters
    ----------
    scenario : the scenario
    seed : the run's seed

    Returns
    -------
    str
    """
    from silo_io.mcap_contract import jsonable

    s = scenario.with_seed(seed)
    content = asdict(s)
    for key in ("source", "description"):
        content.pop(key, None)
    content["material"].pop("note", None)
    for (section, key), default in HASH_OMIT_AT_DEFAULT.items():
        if content[section].get(key) == default:
            content[section].pop(key)
    digest = hashlib.sha256(json.dumps(jsonable(content), sort_keys=True).encode()).hexdigest()
    from .outdir import slug

    return f"{slug(s.name)}-{digest[:10]}-seed{seed}"


#: Seconds a run waits for another process's run of the same cache entry
#: (``SILO_CACHE_WAIT_S`` overrides): longer than any shipped run takes here.
CACHE_WAIT_S = 4 * 3600.0


def simulate(scenario_text: str, seed: int, run_dir: str) -> str:
    """Run one repeat (on a worker) unless its finished outputs are there.

    Parameters
    ----------
    scenario_text : the scenario's TOML
    seed : the run's seed
    run_dir : the run's cache directory

    Returns
    -------
    str
        "simulated" or "reused"
    """
    from .outdir import locked

    same_code()
    d = Path(run_dir)
    if (d / "summary.json").exists():
        return "reused"
    # one writer per cache entry: a run of another validation or calibration sharing the cache
    # is waited for (a lock whose process died is stale and taken over), then reused; the
    # wait has a limit (CACHE_WAIT_S) so a wedged writer is named, not waited on forever
    wait = float(os.environ.get("SILO_CACHE_WAIT_S", CACHE_WAIT_S))
    with locked(d, wait_s=wait, poll_s=2.0):
        if (d / "summary.json").exists():
            return "reused"
        return _simulate_unlocked(scenario_text, seed, d)


def _simulate_unlocked(scenario_text: str, seed: int, d: Path) -> str:
    from dem.simulation import Simulation
    from silo_io.residence_table import write_table
    from silo_io.scenario_toml import parse_scenario

    _keep_unfinished(d)
    d.mkdir(parents=True, exist_ok=True)
    scen = parse_scenario(scenario_text).with_seed(seed)
    result = Simulation(scen, progress=False, status_path=d / "status.json").run(
        d / "run.mcap", scenario_text=scenario_text
    )
    write_table(result.table, d / "residence_times.csv")
    # written last: its presence marks the run finished
    result.summary.write(d / "summary.json")
    (d / "status.json").write_text(json.dumps({"phase": "done"}))
    return "simulated"


def _keep_unfinished(d: Path) -> Path | None:
    """Move an unfinished attempt at a cache entry (a worker killed mid-run: a log but no
    ``summary.json``) aside to ``<entry>.interrupted-<UTC time>`` before the entry is simulated
    again, as ``silo run`` keeps its interrupted runs (:func:`silo.outdir.staged`): its log,
    closed frame by frame, is truth up to the moment it stopped, and a rerun does not destroy
    it. Returns where it went (None if there was nothing)."""
    if not d.is_dir() or not any(d.iterdir()):
        return None
    kept = d.with_name(f"{d.name}.interrupted-{time.strftime('%Y%m%dT%H%M%S', time.gmtime())}")
    n = 1
    while kept.exists():  # two interruptions in one second
        kept, n = kept.with_name(f"{kept.name.split('~')[0]}~{n}"), n + 1
    d.rename(kept)
    logging.getLogger(__name__).warning("unfinished run %s kept as %s", d, kept)
    return kept


def build_table(
    run_dir: str,
    measurement: MeasurementModel,
    seed: int,
    points=None,
    log=None,
    write_to: str | None = None,
):
    """One run's synthetic experiment: the markers at the template ``points`` (default: the
    scenario's own), through the measurement model (seeded by the run's seed).

    Parameters
    ----------
    run_dir : the run's directory
    measurement : the measurement model
    seed : the run's seed
    points : the template ``(z_m, offset_m)`` [m] (None: the scenario's)
    log : the run's log, if read already
    write_to : a folder to write the experiment's files to (table, discharge record, surface
        profiles: :mod:`silo_io.experiment_files`)

    Returns
    -------
    ResidenceTable
    """
    from analysis.validation.synthetic import synthetic_table
    from silo_io.residence_table import read_table
    from silo_io.run_log import read_run

    d = Path(run_dir)
    log = log or read_run(d / "run.mcap", particles="first", fields=False)
    if points is None:
        std = read_table(d / "residence_times.csv")
        points = (std.z_m, std.offset_m)
    table = synthetic_table(log, points[0], points[1], test=d.name)
    rng = np.random.default_rng(seed)
    table = measurement.apply(table, rng, table.experiment.discharge_time_s)
    if write_to is not None:
        from silo_io.experiment_files import write_experiment

        write_experiment(write_to, table, log.surface)
    return table


def score(
    run_dir: str,
    measurement: MeasurementModel,
    seed: int,
    points=None,
    pooled_table=None,
    posterior: bool = False,
    fan_bootstrap: int = 0,
):
    """Read one run, build its synthetic experiment, score every method (on a worker); with
    ``points`` (an adaptive template) only the FCB methods' errors, without intervals (the
    seeding compares errors alone); with ``posterior`` also the
    Bayesian inversion (:mod:`analysis.validation.posterior_score`, minutes a run); with
    ``fan_bootstrap`` the stream-tube fan's interval by that many bootstrap refits.

    Parameters
    ----------
    run_dir : the run's directory
    measurement : the measurement model
    seed : the run's seed
    points : a template ``(z_m, offset_m)`` [m] (None: the scenario's)
    pooled_table : all repeats' experiments, for the CoV peak
    posterior : also sample the posterior
    fan_bootstrap : bootstrap resamples for the fan's interval (0: linearised)

    Returns
    -------
    analysis.validation.records.RunScore
        the scores, the experiment scored in its ``table``
    """
    same_code()  # before the analysis is imported: an edited file would be the one loaded
    from analysis.validation.records import RunScore
    from analysis.validation.scorecard import score_fcb_methods, score_run
    from silo_io.run_log import read_run

    log = read_run(Path(run_dir) / "run.mcap", particles="first", fields=True)
    table = build_table(run_dir, measurement, seed, points, log)
    if points is not None:  # a template compared by its errors alone: no intervals
        return RunScore(fcb=score_fcb_methods(table, log, pooled_table, False), table=table)
    out = score_run(table, log, pooled_table, fan_bootstrap)
    if posterior:
        from analysis.validation.posterior_score import score_posterior

        out = replace(
            out,
            posterior=score_posterior(table, log, timing_sd_s=measurement.timing_sd_s, seed=seed),
        )
    return out


def regime_of(run_dir: str):
    """The measured flow regime of one run at the standard heights (on a worker).

    Parameters
    ----------
    run_dir : the run's directory

    Returns
    -------
    analysis.validation.regime.Regime
    """
    same_code()
    from analysis.validation.regime import measure_regime
    from silo_io.run_log import read_run

    return measure_regime(read_run(Path(run_dir) / "run.mcap", particles=False, fields=True))


def score_pooled(run_dir: str, table, cov):
    """The pooled CoV peak ``cov`` (:func:`~analysis.validation.fcb_scores.pooled_cov_peak`)
    scored against one run's truth (on a worker): that run's ``"CoV peak"`` FCB entry.

    Parameters
    ----------
    run_dir : the run's directory (its log: the truth)
    table : the run's synthetic experiment (:func:`build_table`), for its levels
    cov : the pooled CoV peak

    Returns
    -------
    dict
        truth definition -> FcbError
    """
    from analysis.validation.fcb_scores import score_cov_peak
    from silo_io.run_log import read_run

    log = read_run(Path(run_dir) / "run.mcap", particles="first", fields=False)
    return score_cov_peak(table, log, cov)
