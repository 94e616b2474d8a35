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
   which every method analyses (:mod:`analysis.validation.scorecard`). A run is scored as
   soon as its own simulation ends, while the others still simulate (its tasks,
   :mod:`silo.validation_runs`, wait on its future only); the CoV peak, pooled over the
   repeats, is computed once on a worker when every experiment exists, then scored against
   each run.
4. Adaptive seeding: the first run is the pilot. Its inverted-V FCB and that FCB's bootstrap
   interval place, at each level, as many markers as the standard template has, spread over
   the interval; the other runs are read again at those points and the FCB methods rescored
   (:func:`adaptive_points`). The same runs read on uniform templates 2 and 4 times as dense
   (:func:`dense_points`) bound what any placement could gain. Every other run is then the
   pilot in turn, so the gain is stated over every (pilot, other run) pair with its spread
   over the pilots, not for run 1's pilot alone.
5. :mod:`analysis.report.validation` writes the scorecard (markdown, PNG, JSON).
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from analysis.validation.synthetic import MeasurementModel
from silo_io.summary import RunSummary

from .validation_runs import (  # noqa: F401  (re-exported: the workers' tasks)
    CACHE_WAIT_S,
    HASH_OMIT_AT_DEFAULT,
    build_table,
    regime_of,
    run_key,
    score,
    score_pooled,
    simulate,
)


def adaptive_points(pilot_table, geometry: dict, per_level: int | None = None, template=None):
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
    pilot_table : the pilot run's experiment (or several runs' experiments pooled, a
        sequential pilot: ``benchmarks/sequential_pilot.py``)
    geometry : its geometry header (``width_m``, ``outlet_centre_m``)
    per_level : markers a level (None: the standard template's)
    template : the standard template's experiment, whose points a level give the marker count
        and spacing (None: ``pilot_table``, which then has to be read at the standard template)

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
    template = pilot_table if template is None else template
    for i, lv in enumerate(levels):
        m = pilot_table.level == lv
        z = float(pilot_table.z_m[m][0])
        std = np.sort(np.unique(template.offset_m[template.level == lv]))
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
            client = Client(scheduler, timeout=t)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            what = str(exc).splitlines()[0][:160] if str(exc) else type(exc).__name__
            raise SchedulerError(
                f"--scheduler {scheduler}: no Dask scheduler answered within "
                f"{t:g} s ({type(exc).__name__}: {what})"
            ) from None
        _refuse_stale_workers(client, scheduler)
        return client, None
    import dask

    n = max(os.cpu_count() or 1, 1)
    # no root-task queuing: every simulation is on a worker's queue from the start, where its
    # priority puts it before any scoring. With queuing, the scoring of the first runs took
    # the free workers and a simulation not yet started waited for it (measured on tiny).
    # glibc's own trim threshold, not Dask's 64 KiB (MALLOC_TRIM_THRESHOLD_, which returns
    # freed memory to the system at once): the scoring allocates and frees ~10^5 small
    # arrays, and a tiny run's took 2.5 s on a worker with it, 1.9-2.0 s without, 1.7-1.9 s
    # in a plain process (docs/performance.md, session 20)
    settings = {
        "distributed.scheduler.worker-saturation": float("inf"),
        "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    }
    with dask.config.set(settings):
        cluster = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0"
        )  # any free port: no clash with another cluster
    return Client(cluster), cluster


def _refuse_stale_workers(client, scheduler: str) -> None:
    """One line instead of a traceback deep in a validation when a worker of a long-lived
    ``--scheduler`` loaded the project's code before it changed: what the client sends may
    not exist there (seen in session 12: "Can't get attribute '_after'" when a second
    validation met a worker the first had used). The workers' :data:`CODE_VERSION` must be
    the client's."""
    from .validation_runs import CODE_VERSION, code_version

    try:
        versions = client.run(code_version)
    except (AttributeError, ImportError, RuntimeError):  # too old to have the check
        versions = {"(a worker)": "older"}
    stale = [w for w, ver in versions.items() if ver != CODE_VERSION]
    if stale:
        client.close()
        raise SchedulerError(
            f"--scheduler {scheduler}: worker {stale[0]} runs other code than this command "
            f"(the project's files changed since it loaded them); restart the workers"
        )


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


def _after(_done, fn, *args):
    """``fn(*args)``, on a worker, once the task whose result is ``_done`` has finished (Dask
    runs a task when the futures among its arguments are done): a run's scoring waits on its
    own simulation only, not on every run's."""
    return fn(*args)


def _with_cov(run_score, cov_errors):
    """A run's scores with the pooled CoV peak's entry added last (the order the scorecard
    lists the methods in)."""
    methods = {**run_score.fcb.methods, "CoV peak": cov_errors}
    return replace(run_score, fcb=replace(run_score.fcb, methods=methods))


def _submit_per_run(client, sims: list, run_dirs: dict, seeds: list, measurement, out, opts):
    """What each run needs of its own simulation only, submitted with it: its experiment
    written, its scores but the pooled CoV peak's, its flow regime; lists of futures."""
    runs = list(zip(sims, run_dirs.items(), seeds, strict=True))
    posterior, fan_bootstrap = opts
    tables = [
        client.submit(
            _after,
            f,
            build_table,
            d,
            measurement,
            s,
            None,
            None,
            str(out / "experiments" / k),
            pure=False,
        )
        for f, (k, d), s in runs
    ]
    args = (None, None, posterior, fan_bootstrap)
    scores = [
        client.submit(_after, f, score, d, measurement, s, *args, pure=False)
        for f, (_, d), s in runs
    ]
    regimes = [client.submit(_after, f, regime_of, d, pure=False) for f, (_, d), s in runs]
    return tables, scores, regimes


def _submit_pooled(client, dirs: list, tables: list, interval: bool = True):
    """The CoV peak of the pooled ``tables`` (futures of each run's experiment), computed once
    on a worker (with its bootstrap ``interval``, or not: a template compared by its errors),
    and its scoring against each run of ``dirs`` on that run's experiment (futures, one a
    run)."""
    from analysis.validation.fcb_scores import pooled_cov_peak
    from silo_io.residence_table import ResidenceTable

    pooled = client.submit(ResidenceTable.concat, tables, pure=False)  # futures, on a worker
    cov = client.submit(pooled_cov_peak, pooled, interval, pure=False)
    return [
        client.submit(score_pooled, d, t, cov, pure=False)
        for d, t in zip(dirs, tables, strict=True)
    ]


def _submit_adaptive(client, run_dirs: dict, seeds: list, measurement, tables: list):
    """The adaptive template (its points from the first run's experiment, the pilot) on the
    other runs, the CoV peak on their pooled experiments, the uniform templates
    :data:`DENSE_FACTORS` times as dense (:func:`dense_points`), and every other run as the
    pilot in turn (:func:`_submit_rotated`): the points, and futures of the scores, their CoV
    entries, factor -> the dense templates' FCB scores, and pilot -> its templates' scores.
    ``tables``: futures of each run's standard experiment."""
    pilot_table = tables[0].result()
    pts = adaptive_points(pilot_table, pilot_table.geometry)
    dirs, later = list(run_dirs.values())[1:], seeds[1:]
    adaptive_tables = [
        client.submit(build_table, d, measurement, s, pts, pure=False) for d, s in zip(dirs, later)
    ]
    scores = [
        client.submit(score, d, measurement, s, pts, None, pure=False) for d, s in zip(dirs, later)
    ]
    covs = _submit_pooled(client, dirs, adaptive_tables, interval=False)
    dense = {
        int(f): [
            client.submit(score, d, measurement, s, dense_points(pilot_table, f), None, pure=False)
            for d, s in zip(dirs, later)
        ]
        for f in DENSE_FACTORS
    }
    return pts, scores, covs, dense, _submit_rotated(client, run_dirs, seeds, measurement, tables)


def _pilot_points(pilot_table):
    """:func:`adaptive_points` of a pilot's experiment (on a worker)."""
    return adaptive_points(pilot_table, pilot_table.geometry)


def _submit_rotated(client, run_dirs: dict, seeds: list, measurement, tables: list) -> dict:
    """Runs 2.. each the pilot in turn (issue 14 item 5: the gain with its spread over the
    repeats, not over one pilot's luck): pilot run number -> futures of the other runs'
    scores on its adaptive template, in run order (FCB methods without the pooled CoV peak)."""
    dirs = list(run_dirs.values())
    out = {}
    for p in range(1, len(dirs)):
        pts = client.submit(_pilot_points, tables[p], pure=False)
        out[p + 1] = [
            client.submit(score, d, measurement, s, pts, None, pure=False)
            for i, (d, s) in enumerate(zip(dirs, seeds))
            if i != p
        ]
    return out


def _gather_adaptive(client, points, scores, covs, dense, rotated):
    """:func:`_submit_adaptive`'s futures gathered into an
    :class:`~analysis.validation.records.AdaptiveScores`."""
    from analysis.validation.records import AdaptiveScores

    scores, covs, dense, rotated = client.gather([scores, covs, dense, rotated])
    return AdaptiveScores(
        points=points,
        scores=[_with_cov(r, c) for r, c in zip(scores, covs, strict=True)],
        dense=dense,
        rotated=rotated,
    )


#: Dask priority of the simulations over every scoring task (default 0): a worker free to
#: choose runs a simulation not yet started before it scores a finished run.
SIM_PRIORITY = 10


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
    from silo_io.scenario_toml import builtin_text, load_scenario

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
        futs = {  # simulations first: the long pole (SIM_PRIORITY)
            client.submit(simulate, text, s, d, pure=False, priority=SIM_PRIORITY): k
            for (k, d), s in zip(run_dirs.items(), seeds)
        }
        # every run is scored as soon as its own simulation ends, while the others simulate;
        # only the CoV peak (pooled over the repeats) and the adaptive template wait for all
        per_run = _submit_per_run(
            client, list(futs), run_dirs, seeds, measurement, work, (posterior, fan_bootstrap)
        )
        outcomes = progress_loop(futs, run_dirs, quiet)
        t_sim = time.perf_counter() - t0
        covs = _submit_pooled(client, list(run_dirs.values()), per_run[0])
        adaptive = (
            _submit_adaptive(client, run_dirs, seeds, measurement, per_run[0])
            if adaptive and repeats >= 2
            else None
        )
        scores = [_with_cov(r, c) for r, c in zip(*client.gather([per_run[1], covs]))]
        regimes = client.gather(per_run[2])
        adaptive_scores = None if adaptive is None else _gather_adaptive(client, *adaptive)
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
