"""``silo thesis --posterior``: the Bayesian kinematic inversion (:mod:`analysis.models.posterior`)
on the thesis's model silo (BDC1-3, Table 3.3) and full-scale silo (Test PCB, Table 4.2), beside
the thesis's chosen B and h_t (§6.3: 6.6 mm and 100 mm; 51.6 mm and 1.0 m).

Each chain takes 10-30 minutes here, so its draws are cached by content hash (the table's
rows and header, the chain's settings and :data:`CACHE_VERSION`) in ``<out>/posterior/``: a
rerun reads them back, a changed table or setting samples afresh, and nothing is overwritten.

Compute, then render: :func:`compute_posteriors` returns the posteriors,
:func:`posterior_section` writes the section from them alone.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.core.geometry import geometry_of
from analysis.models.posterior import (
    THESIS_TIMING_SD_S,
    KinematicPosterior,
    fcb_band,
    sample_kinematic_posterior,
)
from analysis.report.tools import Report, fmt

#: Bump when the likelihood or the stored fields change: old caches are then not read.
CACHE_VERSION = 1
#: The chains: 12 walkers, 400 steps, the first 150 dropped (autocorrelation times of 10-40
#: steps on these data; reported with each chain).
CHAIN = {"walkers": 12, "steps": 400, "burn": 150, "seed": 1}
#: Test PCB's markers were collected at the outlet of a silo emptying over 3.5 hours: its
#: timing is taken as one minute (an assumption; the discrepancy term dominates either way).
FULL_SCALE_TIMING_SD_S = 60.0
#: Posterior draws behind each FCB band (each one a 1 %-speed FCB at 18 heights).
FCB_DRAWS = 150


@dataclass(frozen=True)
class Case:
    """One inversion: ``key``, ``title``, the table, its rate override, options, and the
    thesis's ``B_m`` and ``top_layer_m`` to show beside it."""

    key: str
    title: str
    table: object
    rate: object
    options: dict
    thesis_B_m: float
    thesis_top_layer_m: float


def thesis_cases() -> list[Case]:
    """The thesis's inversions: BDC1-3 with constant B and with B(z); Test PCB with constant B
    (Eq. (6.4) rate).

    Returns
    -------
    list of Case
    """
    from analysis.thesis.loaders import load_table_3_3
    from analysis.thesis.tables import load_table_4_2, pcb_discharge_rate_m3_s, thesis_facts

    ms, fs = thesis_facts()["model_silo"], thesis_facts()["full_scale_silo"]
    bdc = load_table_3_3()
    pcb = load_table_4_2()
    model = (ms["kinematic_constant_m"], ms["top_layer_thickness_m"])
    full = (fs["kinematic_constant_m"], fs["top_layer_thickness_m"])
    t = {"timing_sd_s": THESIS_TIMING_SD_S}
    return [
        Case(
            "model_silo", "Model silo BDC1-3, constant B", bdc, None, t | {"vary_B": False}, *model
        ),
        Case("model_silo_B_of_z", "Model silo BDC1-3, B(z) = B0 (1 + g z)", bdc, None, t, *model),
        Case(
            "full_scale",
            "Full-scale Test PCB, constant B, rate Eq. (6.4)",
            pcb,
            pcb_discharge_rate_m3_s,
            # a blank is undetected, not necessarily stayed (§4.4): detected markers only
            {"timing_sd_s": FULL_SCALE_TIMING_SD_S, "vary_B": False, "censored": False},
            *full,
        ),
    ]


def _key(case: Case) -> str:
    tab = case.table
    content = {
        "version": CACHE_VERSION,
        "z": np.asarray(tab.z_m).tolist(),
        "s": np.asarray(tab.offset_m).tolist(),
        "t": [None if not np.isfinite(v) else float(v) for v in tab.residence_s],
        "geometry": tab.geometry,
        "experiment": {
            k: v for k, v in tab.experiment.to_dict().items() if k != "discharge_record"
        },
        "rate": None if case.rate is None else getattr(case.rate, "__name__", "rate"),
        "options": case.options,
        "chain": CHAIN,
    }
    text = json.dumps(content, sort_keys=True, default=str)
    return f"{case.key}-{hashlib.sha256(text.encode()).hexdigest()[:12]}"


def _save(path: Path, p: KinematicPosterior) -> None:
    meta = {
        "names": p.names,
        "fixed": p.fixed,
        "acceptance_fraction": p.acceptance_fraction,
        "steps": p.steps,
        "burn": p.burn,
        "walkers": p.walkers,
        "timing_sd_s": p.timing_sd_s,
        "n_recorded": p.n_recorded,
        "n_censored": p.n_censored,
    }
    tmp = path.with_suffix(".tmp.npz")
    np.savez(
        tmp,
        samples=p.samples,
        log_prob=p.log_prob,
        autocorr_steps=p.autocorr_steps,
        map_theta=p.map_theta,
        meta=json.dumps(meta),
    )
    tmp.replace(path)  # whole or absent: a killed run leaves no half-written cache entry


def _load(path: Path) -> KinematicPosterior:
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        meta["names"] = tuple(meta["names"])
        return KinematicPosterior(
            samples=z["samples"],
            log_prob=z["log_prob"],
            autocorr_steps=z["autocorr_steps"],
            map_theta=z["map_theta"],
            **meta,
        )


def compute_posteriors(
    cache_dir: str | Path, cases: list[Case] | None = None, progress: bool | str = False
) -> dict[str, KinematicPosterior]:
    """Each case's posterior, read from ``cache_dir`` or sampled (and then stored there).

    Parameters
    ----------
    cache_dir : where chains are cached (by the case's content)
    cases : the inversions (default: :func:`thesis_cases`)
    progress : as :func:`~analysis.models.posterior.sample_kinematic_posterior`

    Returns
    -------
    dict of str to KinematicPosterior
        case key -> posterior
    """
    cache = Path(cache_dir)
    cache.mkdir(parents=True, exist_ok=True)
    out = {}
    for case in cases or thesis_cases():
        path = cache / f"{_key(case)}.npz"
        if path.exists():
            out[case.key] = _load(path)
            continue
        print(f"posterior {case.key}: sampling ({CHAIN})", flush=True)
        p = sample_kinematic_posterior(
            case.table, rate=case.rate, progress=progress, **CHAIN, **case.options
        )
        _save(path, p)
        out[case.key] = p
    return out


def _row(case: Case, p: KinematicPosterior, H: float) -> list:
    b = p.interval("B0_m")
    h = p.interval("top_layer_m")
    d = p.interval("discrepancy_s")
    g = p.interval("B_growth_per_m")
    top = p.B_interval(H)
    return [
        case.title,
        f"{1e3 * b.median:.2f} [{1e3 * b.lo:.2f}, {1e3 * b.hi:.2f}]",
        f"{1e3 * top.median:.2f} [{1e3 * top.lo:.2f}, {1e3 * top.hi:.2f}]"
        if "B_growth_per_m" in p.names
        else "= B0",
        f"{g.median:.2f} [{g.lo:.2f}, {g.hi:.2f}]" if "B_growth_per_m" in p.names else "0",
        f"{1e3 * h.median:.0f} [{1e3 * h.lo:.0f}, {1e3 * h.hi:.0f}]",
        f"{d.median:.3g} [{d.lo:.3g}, {d.hi:.3g}]",
        f"{1e3 * case.thesis_B_m:.1f} / {1e3 * case.thesis_top_layer_m:.0f}",
        f"{p.acceptance_fraction:.2f}",
        fmt(float(np.nanmax(p.autocorr_steps)), ".0f"),
        f"{p.walkers} x {p.steps} ({p.burn} burn-in)",
    ]


def posterior_section(
    rep: Report, cases: list[Case], posteriors: dict[str, KinematicPosterior], measured_fcb=None
) -> None:
    """The section: a table of 90 % intervals beside the thesis's choices, and for the model silo
    a figure of the 1 %-speed FCB's posterior band over Table 3.6's measured FCB.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    cases : the inversions
    posteriors : case key -> posterior (:func:`compute_posteriors`)
    measured_fcb : (z [m], radius [m]) of Table 3.6
    """
    rep.section(
        "Bayesian kinematic inversion (issue 14 item 3)",
        "The engineering model as a likelihood of the residence times "
        "(`analysis/models/posterior.py`): timing noise given (the stop watch, "
        f"{THESIS_TIMING_SD_S} s; Test PCB {FULL_SCALE_TIMING_SD_S:g} s), a model-discrepancy sd "
        "fitted, never-left markers censored (Test PCB: detected markers only, §4.4); "
        "emcee's ensemble sampler. Medians and 90 % "
        "intervals; B in mm, g in 1/m, h_t in mm, discrepancy in s.",
    )
    rows, numbers = [], {}
    for case in cases:
        p = posteriors[case.key]
        H = case.table.experiment.fill_height_m
        rows.append(_row(case, p, H))
        numbers[case.key] = {
            n: vars(p.interval(n))
            for n in ("B0_m", "B_growth_per_m", "top_layer_m", "discrepancy_s")
        } | {
            "B_at_fill_height_m": vars(p.B_interval(H)),
            "acceptance_fraction": p.acceptance_fraction,
            "autocorr_steps": p.autocorr_steps.tolist(),
            "thesis": {"B_m": case.thesis_B_m, "top_layer_m": case.thesis_top_layer_m},
        }
    rep.table(
        [
            "data, model",
            "B0 (at the floor)",
            "B at the fill level",
            "g",
            "h_t",
            "discrepancy sd",
            "thesis B / h_t (§6.3)",
            "acceptance",
            "max autocorr. [steps]",
            "chain",
        ],
        rows,
    )
    rep.numbers["posterior"] = numbers
    for case in cases:
        if not case.key.startswith("model_silo"):
            continue
        g = geometry_of(case.table)
        rate = case.table.experiment.discharge_rate_m3_s
        z = np.linspace(0.05, case.table.experiment.fill_height_m, 18)
        band = fcb_band(posteriors[case.key], g, z, rate, draws=FCB_DRAWS)
        with rep.figure(
            f"posterior_fcb_{case.key}.png",
            f"{case.title}: the 1 %-speed model FCB's 90 % posterior band (Watson and Rotter's "
            "definition, B's uncertainty carried to the boundary) against Table 3.6's measured FCB",
            size=(6, 5),
        ) as (fig, ax):
            (name,) = band.median
            ax.fill_betweenx(1e3 * z, 1e3 * band.lo[name], 1e3 * band.hi[name], alpha=0.3)
            ax.plot(1e3 * band.median[name], 1e3 * z, label="posterior median")
            if measured_fcb is not None:
                ax.plot(1e3 * measured_fcb[1], 1e3 * measured_fcb[0], "ko", label="Table 3.6")
            ax.set(xlabel="radius [mm]", ylabel="height [mm]", xlim=(0, 1e3 * g.outer_wall_m))
            ax.legend()


def write_posterior_report(out_dir: str | Path, progress: bool | str = False) -> Path:
    """``<out_dir>/posterior.md`` (+ figures, ``posterior.json``), chains cached in
    ``<out_dir>/posterior/``.

    Parameters
    ----------
    out_dir : the output folder
    progress : as :func:`~analysis.models.posterior.sample_kinematic_posterior`

    Returns
    -------
    pathlib.Path
        ``posterior.md``
    """
    from analysis.thesis.loaders import load_table_3_6

    cases = thesis_cases()
    posteriors = compute_posteriors(Path(out_dir) / "posterior", cases, progress)
    rep = Report(out_dir, "Thesis data: the Bayesian kinematic inversion")
    t36 = load_table_3_6()
    posterior_section(rep, cases, posteriors, (t36["z_m"], t36["concentric_m"]))
    return rep.write("posterior")
