"""``silo validate``: repeated synthetic experiments on Dask, scored against the truth.

1. K runs of a scenario (seeds ``seed0 .. seed0 + K - 1``: independent fills) go to a Dask
   cluster: a ``LocalCluster`` with one single-threaded worker process per core by default
   (pymunk holds the GIL), or the scheduler at ``--scheduler``. Each run lives in
   ``OUT/runs/<key>/`` with ``key`` = the scenario's name, a hash of the resolved scenario and
   the seed, so a finished run (its ``summary.json`` written last) is reused and an
   interrupted validation resumes where it stopped; a run cut short (its worker killed) is
   moved aside to ``<key>.interrupted-<UTC time>`` and simulated again, never overwritten.
2. While they run, each worker keeps a ``status.json`` beside its run (phase, simulated time,
   particles out, left); the client shows one bar per run and one overall.
3. Each run's log gives the synthetic experiment (the scenario's template, through the
   measurement model), written to ``OUT/experiments/<key>/`` in the form of a real test
   (residence times, discharge record, surface profiles: :mod:`silo_io.experiment_files`),
   which every method analyses; :mod:`analysis.validation.scorecard` scores them, the CoV peak on the
   pooled repeats.
4. Adaptive seeding: the first run is the pilot. Its inverted-V FCB and that FCB's bootstrap
   interval place, at each level, as many markers as the standard template has, spread over
   the interval; the other runs are read again at those points and the FCB methods rescored
   (:func:`adaptive_points`). The same runs read on uniform templates 2 and 4 times as dense
   (:func:`dense_points`) bound what any placement could gain.
5. :mod:`analysis.report.validation` writes the scorecard (markdown, PNG, JSON).
"""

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
from silo_io.summary import RunSummary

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
    from silo_io.scenario import parse_scenario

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
    ``points`` (an adaptive template) only the FCB methods; with ``posterior`` also the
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
    from analysis.validation.records import RunScore
    from analysis.validation.scorecard import score_fcb_methods, score_run
    from silo_io.run_log import read_run

    log = read_run(Path(run_dir) / "run.mcap", particles="first", fields=True)
    table = build_table(run_dir, measurement, seed, points, log)
    if points is not None:
        return RunScore(fcb=score_fcb_methods(table, log, pooled_table), table=table)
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
    from analysis.validation.regime import measure_regime
    from silo_io.run_log import read_run

    return measure_regime(read_run(Path(run_dir) / "run.mcap", particles=False, fields=True))


def adaptive_points(pilot_table, geometry: dict, per_level: int | None = None):
    """Template points spread over the pilot's FCB interval (issue 14 item 5).

    The pilot is the inverted V with its 90 % bootstrap interval over markers
    (:func:`analysis.methods.intervals.bootstrap_interval`: the interval whose coverage of the
    truth the scorecard measures best calibrated). At each level: the centre and, per side,
    markers evenly over the interval widened by one fine spacing at each end (so the rings
    straddle the boundary), the fine spacing a third of the standard template's; where the
    pilot has no interval, around its FCB at that spacing, or around half the way to the wall.
    Never beyond the walls; the same number of markers a level as the standard template.

    Parameters
    ----------
    pilot_table : the pilot run's experiment
    geometry : its geometry header (``width_m``, ``outlet_centre_m``)
    per_level : markers a level (None: the standard template's)

    Returns
    -------
    z_m, offset_m : numpy.ndarray
        the points [m]
    """
    from analysis.methods.fcb_inverted_v import inverted_v
    from analysis.methods.intervals import bootstrap_interval

    T = pilot_table.experiment.discharge_time_s
    iv = inverted_v(pilot_table, T)
    ivb = bootstrap_interval(lambda t: inverted_v(t, T), pilot_table)
    levels = np.unique(pilot_table.level)
    lo_wall = -geometry["outlet_centre_m"]
    hi_wall = geometry["width_m"] - geometry["outlet_centre_m"]
    zs, offs = [], []
    for i, lv in enumerate(levels):
        m = pilot_table.level == lv
        z = float(pilot_table.z_m[m][0])
        std = np.sort(np.unique(pilot_table.offset_m[m]))
        n = per_level or len(std)
        fine = float(np.median(np.diff(std))) / 3 if len(std) > 1 else 0.01
        k = (n - 1) // 2
        pts = [0.0]
        for side, wall in (("left", lo_wall), ("right", hi_wall)):
            lo = ivb.lo_m.get(side, np.full(len(levels), np.nan))[i]
            hi = ivb.hi_m.get(side, np.full(len(levels), np.nan))[i]
            f = iv.fcb_m.get(side, np.full(len(levels), np.nan))[i]
            if np.isfinite(lo) and np.isfinite(hi) and k > 1:
                cand = np.linspace(lo - fine, hi + fine, k)
            else:
                centre = abs(f) if np.isfinite(f) else abs(wall) / 2
                cand = centre + fine * (np.arange(k) - (k - 1) / 2)
            cand = np.clip(cand, fine / 2, abs(wall) - fine / 2)
            pts += list((-1.0 if side == "left" else 1.0) * cand)
        pts = sorted(set(np.round(pts, 6)))[:n]
        zs += [z] * len(pts)
        offs += pts
    return np.array(zs), np.array(offs)


def dense_points(table, factor: int) -> tuple[np.ndarray, np.ndarray]:
    """A uniform template ``factor`` times as dense as ``table``'s own, over the same span.

    At each level the markers lie every ``s / factor`` from the standard template's first
    offset to its last (``s``: the standard spacing, their median difference [m]), so it holds
    every standard point and ``factor - 1`` more in each gap: ``(n - 1) factor + 1`` markers
    where the standard template has ``n``. The bound on adaptive seeding (issue 14 item 5) is
    read from it: if an FCB method's error does not fall on a template with more markers
    everywhere, that error is the method's bias, which no placement of the same markers can
    remove.

    Parameters
    ----------
    table : the standard template's experiment
    factor : the density factor, an integer >= 1

    Returns
    -------
    z_m, offset_m : numpy.ndarray
        the points [m]
    """
    if int(factor) < 1:
        raise ValueError(f"factor: expected an integer >= 1, got {factor!r}")
    zs, offs = [], []
    for lv in np.unique(table.level):
        m = table.level == lv
        std = np.sort(np.unique(table.offset_m[m]))
        s = float(np.median(np.diff(std))) / int(factor) if len(std) > 1 else 0.0
        n = int(round((std[-1] - std[0]) / s)) + 1 if s > 0 else 1
        pts = std[0] + s * np.arange(n)
        zs += [float(table.z_m[m][0])] * n
        offs += list(np.round(pts, 6))
    return np.array(zs), np.array(offs)


def progress_loop(futures: dict, run_dirs: dict, quiet: bool) -> list[str]:
    """Bars per run (from their status.json) and overall, until every future is done (off a
    terminal: a line every 15 s).

    Parameters
    ----------
    futures : future -> run key
    run_dirs : run key -> run directory
    quiet : no bars, no lines

    Returns
    -------
    list of str
        each run's outcome ("simulated" or "reused")
    """
    from tqdm import tqdm

    from dem.progress import on_terminal

    if quiet:
        return [f.result() for f in futures]
    if not on_terminal():
        return _progress_lines(futures, run_dirs)
    overall = tqdm(total=len(futures), desc="runs finished", position=0)
    bars = {
        k: tqdm(total=1, desc=k[:40], position=i + 1, unit="particles")
        for i, k in enumerate(run_dirs)
    }
    pending = set(futures)
    while pending:
        for f in list(pending):
            if f.done():
                pending.discard(f)
                f.result()  # re-raise a worker's error here
                overall.update(1)
        for k, d in run_dirs.items():
            st = Path(d) / "status.json"
            try:
                s = json.loads(st.read_text())
            except (OSError, ValueError):
                continue
            b = bars[k]
            if s.get("phase") == "done":
                b.total, b.n = max(b.total, 1), max(b.total, 1)
                b.set_postfix_str("done")
            else:
                b.total = max(int(s.get("total", 1)), 1)
                b.n = int(s.get("done", 0))
                b.set_postfix_str(
                    f"{s.get('phase')} t={s.get('t_s', 0):.1f} s left={s.get('left', '-')}"
                )
            b.refresh()
        time.sleep(0.5)
    for b in bars.values():
        b.close()
    overall.close()
    return [f.result() for f in futures]


def _run_status(d: str) -> str:
    try:
        s = json.loads((Path(d) / "status.json").read_text())
    except (OSError, ValueError):
        return "waiting"
    if s.get("phase") == "done":
        return "done"
    return f"{s.get('phase')} t={s.get('t_s', 0):.1f} s {s.get('done', 0)}/{s.get('total', '-')}"


def _progress_lines(futures: dict, run_dirs: dict) -> list[str]:
    """Off a terminal: one line every 15 s with each run's phase, until all are done."""
    from dem.progress import LineReporter

    line = LineReporter()
    pending = set(futures)
    t0 = time.perf_counter()
    while pending:
        for f in list(pending):
            if f.done():
                pending.discard(f)
                f.result()  # re-raise a worker's error here
        states = "; ".join(f"{k[-24:]}: {_run_status(d)}" for k, d in run_dirs.items())
        line(
            f"runs finished {len(futures) - len(pending)}/{len(futures)} "
            f"({time.perf_counter() - t0:.0f} s): {states}",
            force=not pending,
        )
        time.sleep(0.5)
    return [f.result() for f in futures]


class SchedulerError(RuntimeError):
    """The --scheduler address could not be reached as a Dask scheduler (one line)."""


#: Seconds to wait for a --scheduler to answer (``SILO_SCHEDULER_TIMEOUT_S`` overrides).
SCHEDULER_TIMEOUT_S = 10.0


def client_for(scheduler: str | None, timeout_s: float | None = None):
    """A Dask client: the given scheduler, or a LocalCluster with one worker process per core.

    Parameters
    ----------
    scheduler : the scheduler's address (None: a LocalCluster)
    timeout_s : how long to wait for it [s] (default: :data:`SCHEDULER_TIMEOUT_S`)

    Returns
    -------
    client : dask.distributed.Client
    cluster : dask.distributed.LocalCluster or None
        the cluster to close (None for a given scheduler)

    Raises
    ------
    SchedulerError
        when the scheduler does not answer in time
    """
    from dask.distributed import Client, LocalCluster

    if scheduler:
        t = timeout_s or float(os.environ.get("SILO_SCHEDULER_TIMEOUT_S", SCHEDULER_TIMEOUT_S))
        try:
            return Client(scheduler, timeout=t), None
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            what = str(exc).splitlines()[0][:160] if str(exc) else type(exc).__name__
            raise SchedulerError(
                f"--scheduler {scheduler}: no Dask scheduler answered within "
                f"{t:g} s ({type(exc).__name__}: {what})"
            ) from None
    n = max(os.cpu_count() or 1, 1)
    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0"
    )  # any free port: no clash with another cluster
    return Client(cluster), cluster


def validate(scenario_name: str, repeats: int, out: Path, **options) -> Path:
    """The whole validation of one scenario (module docstring).

    ``out`` is locked for the whole validation (:func:`silo.outdir.locked`): a second
    validation into it is refused at once with an ``OutputError`` naming the process that
    holds it, so two never write one scorecard.

    Parameters
    ----------
    scenario_name : a shipped scenario or a TOML file
    repeats : the independent fills
    out : the output folder
    **options : :func:`_validate`'s ``scheduler``, ``measurement``, ``seed0``, ``quiet``,
        ``adaptive``, ``posterior``, ``fan_bootstrap``

    Returns
    -------
    pathlib.Path
        ``scorecard.md``
    """
    from .outdir import locked

    out = Path(out)
    with locked(out):
        return _validate(scenario_name, repeats, out, **options)


def _score_standard(
    client,
    run_dirs: dict,
    seeds: list,
    measurement,
    out: Path,
    posterior: bool = False,
    fan_bootstrap: int = 0,
) -> list:
    """The standard template on the workers: each run's experiment written and scored, the
    CoV peak on the pooled repeats."""
    from silo_io.residence_table import ResidenceTable

    tables = client.gather(
        [
            client.submit(
                build_table, d, measurement, s, None, None, str(out / "experiments" / k), pure=False
            )
            for (k, d), s in zip(run_dirs.items(), seeds)
        ]
    )
    pooled = ResidenceTable.concat(tables)
    return client.gather(
        [
            client.submit(
                score, d, measurement, s, None, pooled, posterior, fan_bootstrap, pure=False
            )
            for d, s in zip(run_dirs.values(), seeds)
        ]
    )


def _score_adaptive(client, run_dirs: dict, seeds: list, measurement, pilot_table):
    """The adaptive template (its points from the first run's experiment, the pilot) on the
    other runs, the CoV peak on their pooled experiments: an
    :class:`~analysis.validation.records.AdaptiveScores` without its dense templates."""
    from analysis.validation.records import AdaptiveScores
    from silo_io.residence_table import ResidenceTable

    pts = adaptive_points(pilot_table, pilot_table.geometry)
    dirs = list(run_dirs.values())[1:]
    tables = client.gather(
        [
            client.submit(build_table, d, measurement, s, pts, pure=False)
            for d, s in zip(dirs, seeds[1:])
        ]
    )
    pooled = ResidenceTable.concat(tables)
    scores = client.gather(
        [
            client.submit(score, d, measurement, s, pts, pooled, pure=False)
            for d, s in zip(dirs, seeds[1:])
        ]
    )
    return AdaptiveScores(points=pts, scores=scores)


def _score_dense(client, run_dirs: dict, seeds: list, measurement, std_table, factors) -> dict:
    """The jump rule and the inverted V on uniform templates ``factors`` times as dense as the
    standard one (:func:`dense_points`), on the runs the adaptive template is scored on (all
    but the pilot): factor -> each run's FCB scores."""
    dirs = list(run_dirs.values())[1:]
    out = {}
    for f in factors:
        pts = dense_points(std_table, f)
        out[int(f)] = client.gather(
            [
                client.submit(score, d, measurement, s, pts, None, pure=False)
                for d, s in zip(dirs, seeds[1:])
            ]
        )
    return out


#: How many times denser than the standard template the bound on adaptive seeding is read
#: from (:func:`dense_points`).
DENSE_FACTORS = (2, 4)


def _validate(
    scenario_name: str,
    repeats: int,
    out: Path,
    *,
    scheduler: str | None = None,
    measurement: MeasurementModel | None = None,
    seed0: int | None = None,
    quiet: bool = False,
    adaptive: bool = True,
    posterior: bool = False,
    fan_bootstrap: int = 0,
) -> Path:
    measurement = MeasurementModel() if measurement is None else measurement
    from analysis.report.validation import write_report
    from silo_io.scenario import builtin_text, load_scenario

    scenario = load_scenario(scenario_name)
    path = Path(scenario_name)
    text = path.read_text() if path.is_file() else builtin_text(scenario_name)
    seed0 = scenario.numerics.seed if seed0 is None else seed0
    seeds = [seed0 + k for k in range(repeats)]
    # every path a worker gets is absolute: its working directory is its own (a scheduler
    # started elsewhere), and a relative run directory would be simulated again there
    work = out.absolute()
    run_dirs = {run_key(scenario, s): str(work / "runs" / run_key(scenario, s)) for s in seeds}
    t0 = time.perf_counter()
    client, cluster = client_for(scheduler)
    try:
        futs = {
            client.submit(simulate, text, s, d, pure=False): k
            for (k, d), s in zip(run_dirs.items(), seeds)
        }
        outcomes = progress_loop(futs, run_dirs, quiet)
        t_sim = time.perf_counter() - t0
        scores = _score_standard(
            client, run_dirs, seeds, measurement, work, posterior, fan_bootstrap
        )
        adaptive_scores = (
            _score_adaptive(client, run_dirs, seeds, measurement, scores[0].table)
            if adaptive and repeats >= 2
            else None
        )
        if adaptive_scores is not None:
            dense = _score_dense(
                client, run_dirs, seeds, measurement, scores[0].table, DENSE_FACTORS
            )
            adaptive_scores = replace(adaptive_scores, dense=dense)
        regimes = client.gather(
            [client.submit(regime_of, d, pure=False) for d in run_dirs.values()]
        )
        t_all = time.perf_counter() - t0
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    summaries = [RunSummary.read(Path(d) / "summary.json") for d in run_dirs.values()]
    timing = {
        "wall_s": t_all,
        "simulate_wall_s": t_sim,
        "reused_runs": outcomes.count("reused"),
        "run_wall_s": [s.wall_time_s for s in summaries],
        "workers": (os.cpu_count() if scheduler is None else None),
    }
    return write_report(
        out,
        scenario,
        list(run_dirs.values()),
        scores,
        adaptive_scores,
        measurement,
        timing,
        regimes,
    )
