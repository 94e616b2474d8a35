"""``silo calibrate CALIBRATION.toml``: scenario parameters calibrated against the thesis's
flow regime on Dask.

1. **Proxy stage.** optuna's TPE sampler (or a scrambled Sobol design, ``sampler = "qmc"``;
   both seeded) proposes points in the calibration's
   parameter ranges; each point is the base scenario with the point's values and the proxy
   overrides (a shallow fill, say), run on every proxy seed. Points are asked in batches of
   as many as there are workers, all of a batch run before any is told, and told in order:
   the search is deterministic, and a rerun replays it, finding every finished run in the
   cache.
2. **Full stage.** The ``keep`` best distinct proxy points run at full size on every full
   seed, with each companion (e.g. the eccentric outlet, for the rate ratio) beside them.
   The best point is the one with the lowest mean loss over the full seeds.
3. **Cache.** Every run lives in ``OUT/runs/<name>-<hash>-seed<N>/`` (the hash of the
   resolved scenario, as in ``silo validate``); its ``regime.json`` (the measured regime,
   :mod:`analysis.validation.regime`) is written once and reused.
4. **Loss.** Per target, ``weight x (error / tolerance)^2``, summed: FCB half-width error
   relative to the target at each height (averaged over heights); a jammed run costs
   ``jam_penalty`` on top. A point's loss is the mean over its seeds.
5. **Report.** ``OUT/calibration.md`` (targets against each candidate, the best point with
   its spread over seeds, every proxy trial), ``OUT/regime.png`` (channel half-width against
   height of the candidates beside Table 3.6), ``OUT/calibration.json``, and
   ``OUT/best.toml``, the best point's full-size scenario (``OUT/best-<companion>.toml``
   beside it for each companion).
"""

from __future__ import annotations

import functools
import json
import os
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from silo_io.summary import RunSummary

from .calibration_spec import Calibration, Target

if TYPE_CHECKING:  # analysis is imported on the workers, when a run is measured
    from analysis.validation.regime import Regime


class CalibrationError(RuntimeError):
    """A calibration that cannot go on as asked (one line)."""


def apply_overrides(text: str, overrides) -> str:
    """A scenario's TOML with overrides set, validated.

    Parameters
    ----------
    text : the scenario's TOML
    overrides : ``("section.key", value)`` pairs

    Returns
    -------
    str
        the TOML with the overrides

    Raises
    ------
    ScenarioError
        one line naming the point and the key, when the result is not a valid scenario
    """
    import tomli_w

    from silo_io.scenario_toml import parse_scenario

    doc = tomllib.loads(text)
    for key, value in overrides:
        *path, leaf = key.split(".")
        node = doc
        for p in path:
            node = node.setdefault(p, {})
        node[leaf] = (
            float(value)
            if isinstance(value, (float, np.floating))
            else (int(value) if isinstance(value, (np.integer,)) else value)
        )
    out = tomli_w.dumps(doc)
    parse_scenario(out, where=f"calibration point {dict(overrides)}")  # one-line error if bad
    return out


def run_point(scenario_text: str, seed: int, run_dir: str, heights_m):
    """Simulate (unless cached) and measure one run's regime (on a worker).

    Parameters
    ----------
    scenario_text : the point's scenario TOML
    seed : the run's seed
    run_dir : the run's cache directory
    heights_m : the heights the regime is measured at [m]

    Returns
    -------
    analysis.validation.regime.Regime
        read back from the run's ``regime.json`` record (the run's wall time beside it), so a
        fresh run and a cached one give the loss the same numbers
    """
    from analysis.validation.regime import Regime, measure_regime
    from silo_io.run_log import read_run

    from .validation import simulate

    d = Path(run_dir)
    cached = d / "regime.json"
    if _cached(run_dir):
        return Regime.from_dict(json.loads(cached.read_text()))
    simulate(scenario_text, seed, run_dir)
    log = read_run(d / "run.mcap", particles=False, fields=True)
    record = measure_regime(log, heights_m).to_dict()
    record["wall_time_s"] = RunSummary.read(d / "summary.json").wall_time_s
    tmp = cached.with_suffix(".tmp")
    tmp.write_text(json.dumps(record, allow_nan=True))
    tmp.replace(cached)
    return Regime.from_dict(record)


def _err(target: Target, reg: Regime, companions: dict[str, Regime]) -> float:
    """The target's error in units of its tolerance (squared later); NaN counts as 3."""
    k = target.kind
    if k == "fcb_halfwidth":
        got = np.asarray(reg.fcb_halfwidth_m[target.definition], float)
        want = np.asarray(target.value, float)[: len(got)]
        rel = (got[: len(want)] - want) / want / target.tolerance
        rel = np.where(np.isfinite(rel), rel, 3.0)
        return float(np.sqrt(np.mean(rel**2)))
    if k == "channel_profile":
        got = np.asarray(reg.channel_fraction(target.definition), float)
        want = np.asarray(target.value, float)[: len(got)]
        err = (got[: len(want)] - want) / target.tolerance
        err = np.where(np.isfinite(err), err, 3.0)
        return float(np.sqrt(np.mean(err**2)))
    if k == "regime_number":
        v = reg.regime_number_by(target.definition)
    elif k == "B_over_d":
        v = reg.B_eff_converging_m / reg.diameter_m
    elif k == "repose_deg":
        v = reg.repose_deg
    elif k == "stagnant_fraction":
        v = reg.stagnant_fraction
    elif k == "wall_over_axis":
        vals = np.asarray(reg.wall_over_axis, float)
        v = float(np.nanmean(vals)) if np.isfinite(vals).any() else float("nan")
    elif k == "rate_ratio":
        comp = companions.get(target.companion)
        v = comp.rate_m2_per_s / reg.rate_m2_per_s if comp else float("nan")
    else:  # pragma: no cover - the spec rejects unknown kinds
        raise ValueError(k)
    e = (v - float(target.value)) / target.tolerance
    return float(e) if np.isfinite(e) else 3.0


def loss(
    cal: Calibration,
    reg: Regime,
    companions: dict[str, Regime] | None = None,
    use_rate_ratio: bool = True,
) -> tuple[float, dict[str, float]]:
    """The loss of one run (module docstring, item 4).

    Parameters
    ----------
    cal : the calibration
    reg : the run's measured regime
    companions : companion name -> the companion run's regime (the rate ratio's)
    use_rate_ratio : score the rate-ratio target (the proxy stage has no companions)

    Returns
    -------
    loss : float
    parts : dict of str to float
        target kind -> error in tolerances
    """
    parts = {}
    total = 0.0
    for t in cal.targets:
        if t.kind == "rate_ratio" and not use_rate_ratio:
            continue
        e = _err(t, reg, companions or {})
        parts[t.kind] = e
        total += t.weight * e * e
    if reg.jammed:
        total += cal.jam_penalty
    return total, parts


@dataclass
class Point:
    """One calibration point: its parameter values and every run made of it."""

    params: dict[str, Any]
    stage: str
    trial: int
    runs: list[Regime] = field(default_factory=list)  #: the measured regime, one per seed
    companions: dict[str, list[Regime]] = field(default_factory=dict)
    losses: list[float] = field(default_factory=list)
    parts: list[dict] = field(default_factory=list)
    keys: list[str] = field(default_factory=list)

    @property
    def loss(self) -> float:
        return float(np.mean(self.losses)) if self.losses else float("inf")


def _distributions(cal: Calibration):
    import optuna

    out = {}
    for p in cal.parameters:
        if p.choices:
            out[p.key] = optuna.distributions.CategoricalDistribution(list(p.choices))
        else:
            out[p.key] = optuna.distributions.FloatDistribution(p.low, p.high, log=p.log)
    return out


def _cached(d: str) -> bool:
    return (Path(d) / "regime.json").exists() and (Path(d) / "summary.json").exists()


def _run_batch(
    client,
    cal,
    base_text,
    points: list[Point],
    stage,
    out: Path,
    quiet: bool,
    companions: bool,
    cached_only: bool = False,
) -> list[str]:
    """Run every seed (and companion) of ``points`` on the cluster; fill their runs and
    losses. With ``cached_only`` nothing is simulated: runs not in the cache are left out
    and their keys returned."""
    from silo_io.scenario_toml import parse_scenario

    from .validation import progress_loop, run_key

    jobs = []  # (point, companion name or "", seed, key, future)
    futs, dirs, by_key = {}, {}, {}
    missing: list[str] = []
    runs_dir = out.absolute() / "runs"  # absolute: a worker has its own working directory
    for pt in points:
        overrides = tuple(pt.params.items()) + tuple(stage.overrides)
        variants = [("", overrides)]
        if companions:
            variants += [(name, overrides + tuple(ov)) for name, ov in cal.companions]
        for comp, ov in variants:
            text = apply_overrides(base_text, ov)
            scen = parse_scenario(text)
            for seed in stage.seeds:
                key = run_key(scen, seed)
                d = str(runs_dir / key)
                if cached_only and not _cached(d):
                    missing.append(key)
                    continue
                if key not in by_key:  # one run per distinct scenario and seed, never two writers
                    by_key[key] = client.submit(
                        run_point, text, seed, d, stage.heights_m, pure=False
                    )
                    futs[by_key[key]] = key
                    dirs[key] = d
                f = by_key[key]
                jobs.append((pt, comp, seed, key, f))
    progress_loop(futs, dirs, quiet)
    for pt, comp, _seed, key, f in jobs:
        reg = f.result()
        if comp:
            pt.companions.setdefault(comp, []).append(reg)
        else:
            pt.runs.append(reg)
            pt.keys.append(key)
    for pt in points:
        pt.losses, pt.parts = [], []
        for i, reg in enumerate(pt.runs):
            comp = {c: runs[i] for c, runs in pt.companions.items() if i < len(runs)}
            lo, parts = loss(cal, reg, comp, use_rate_ratio=companions and bool(comp))
            pt.losses.append(lo)
            pt.parts.append(parts)
    return missing


def calibrate(path: str | Path, out: Path, **options) -> Path:
    """The whole calibration (module docstring). With ``cached_only`` it simulates nothing: the
    search replays over the runs in the cache, stops at the first proxy point that has none,
    and the report names every missing run.

    ``out`` is locked for the whole calibration (:func:`silo.outdir.locked`): a second one
    into it is refused at once with an ``OutputError`` naming the process that holds it.

    Parameters
    ----------
    path : the calibration's TOML
    out : the output folder
    **options : :func:`_calibrate`'s ``scheduler``, ``quiet``, ``log``, ``cached_only``

    Returns
    -------
    pathlib.Path
        ``calibration.md``
    """
    from .outdir import locked

    out = Path(out)
    with locked(out):
        return _calibrate(path, out, **options)


def _calibrate(
    path: str | Path,
    out: Path,
    *,
    scheduler: str | None = None,
    quiet: bool = False,
    log=print,
    cached_only: bool = False,
) -> Path:
    import optuna

    from silo_io.scenario_toml import ScenarioError, builtin_text

    from .calibration_spec import load_calibration
    from .validation import client_for

    cal = load_calibration(path)
    base = Path(cal.base_scenario)
    try:
        base_text = base.read_text() if base.is_file() else builtin_text(cal.base_scenario)
    except ScenarioError as exc:
        raise ScenarioError(f"{path}: [calibration].base_scenario: {exc}") from None
    _preflight(cal, base_text)
    out.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=_sampler(cal))
    t0 = time.perf_counter()
    client, cluster = client_for(scheduler)
    missing: list[str] = []
    try:
        run = functools.partial(
            _run_batch, client, cal, base_text, out=out, quiet=quiet, cached_only=cached_only
        )
        batch = max(1, len(client.scheduler_info().get("workers", {})) or os.cpu_count() or 1)
        proxy = _proxy_stage(study, cal, run, batch, missing, log, t0)
        full = _full_points(proxy, cal.full.keep)
        missing += run(full, cal.full, companions=True)
        log(
            f"full: {len(full)} points x {len(cal.full.seeds)} seeds done "
            f"({time.perf_counter() - t0:.0f} s)"
        )
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    if not any(p.runs for p in full):
        raise CalibrationError(
            f"{out}/runs: no full-stage run of this calibration in the cache"
            f" ({len(missing)} missing); run it without --cached-only"
        )
    full = [p for p in full if p.runs]
    best = min(full, key=lambda p: p.loss)
    _write_best(out, path, base_text, cal, best)
    from analysis.report.regime import write_calibration_report

    return write_calibration_report(
        out, cal, proxy, full, best, wall_s=time.perf_counter() - t0, missing=missing
    )


def _sampler(cal):
    """The calibration's optuna sampler, seeded: a grid, a scrambled Sobol sequence or TPE."""
    import optuna

    if cal.sampler == "grid":
        return optuna.samplers.GridSampler(
            {p.key: list(p.choices) for p in cal.parameters}, seed=cal.sampler_seed
        )
    if cal.sampler == "qmc":
        return optuna.samplers.QMCSampler(qmc_type="sobol", scramble=True, seed=cal.sampler_seed)
    return optuna.samplers.TPESampler(
        seed=cal.sampler_seed, n_startup_trials=max(2, cal.proxy.trials // 3)
    )


def _proxy_stage(study, cal, run, batch: int, missing: list, log, t0: float) -> list[Point]:
    """The proxy stage: batches of ``batch`` points (the cluster's workers) asked of the
    study, run (``run``: :func:`_run_batch` with the client bound; the keys it could not find
    in the cache go to ``missing``) and told their loss."""
    dists = _distributions(cal)
    proxy: list[Point] = []
    while len(proxy) < cal.proxy.trials:
        n = min(batch, cal.proxy.trials - len(proxy))
        trials = [study.ask(dists) for _ in range(n)]
        pts = [Point(dict(t.params), "proxy", t.number) for t in trials]
        missing += run(pts, cal.proxy, companions=False)
        for t, pt in zip(trials, pts):
            _tell(study, t, pt.loss)
        proxy += [pt for pt in pts if pt.runs]
        if any(not pt.runs for pt in pts):
            break  # cached only: the replay ends here
        best = min(proxy, key=lambda p: p.loss)
        log(
            f"proxy: {len(proxy)}/{cal.proxy.trials} points, best loss {best.loss:.3g} "
            f"at {_fmt(best.params)} ({time.perf_counter() - t0:.0f} s)"
        )
    return proxy


def _full_points(proxy: list[Point], keep: int) -> list[Point]:
    """The ``keep`` best distinct proxy points, for the full stage."""
    full, seen = [], set()
    for pt in sorted(proxy, key=lambda p: p.loss):
        sig = json.dumps(pt.params, sort_keys=True)
        if sig not in seen and len(full) < keep:
            seen.add(sig)
            full.append(Point(dict(pt.params), "full", pt.trial))
    return full


def _write_best(out: Path, path, base_text: str, cal, best: Point) -> None:
    """``best.toml`` (the base scenario with the best point's values) and its companions."""
    best_ov = tuple(best.params.items()) + tuple(cal.full.overrides)
    head = f"# calibrated by silo calibrate {path} (best full-stage point, trial {best.trial})\n"
    (out / "best.toml").write_text(head + apply_overrides(base_text, best_ov))
    for name, ov in cal.companions:
        (out / f"best-{name}.toml").write_text(
            head.replace(")\n", f", companion {name})\n")
            + apply_overrides(base_text, best_ov + tuple(ov))
        )


def _tell(study, trial, loss: float) -> None:
    """``study.tell`` for ask/tell use: optuna's GridSampler calls ``study.stop()`` once the
    grid is used up, which raises outside ``optimize``; the trial is stored before that
    (``optuna.study._tell``: the state is set in a ``finally``), so the stop is dropped."""
    try:
        study.tell(trial, loss)
    except RuntimeError as exc:
        if "Study.stop" not in str(exc):
            raise


def _preflight(cal: Calibration, base_text: str) -> None:
    """Every stage and companion at the ranges' ends is a valid scenario (one-line error
    naming the key otherwise), before any cluster starts."""
    for pick in (0, -1):
        point = tuple(
            (p.key, p.choices[pick] if p.choices else (p.low, p.high)[pick]) for p in cal.parameters
        )
        apply_overrides(base_text, point + tuple(cal.proxy.overrides))
        for _, ov in ((None, ()),) + cal.companions:
            apply_overrides(base_text, point + tuple(cal.full.overrides) + tuple(ov))


def _fmt(params: dict) -> str:
    return ", ".join(
        f"{k.split('.')[-1]}={v:.3g}" if isinstance(v, float) else f"{k.split('.')[-1]}={v}"
        for k, v in params.items()
    )
