"""Report sections for one residence-time dataset (any geometry): the figures of the thesis's
chapter 3-4 analyses (Figs 3.9-3.15, 3.22-3.28, 3.35-3.41, 4.9-4.11) and the three FCB methods,
each beside a measured FCB when one is given."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from analysis.core.tracer_groups import distances, level_heights, times_or_total
from analysis.methods.fcb_cov import CovPeakResult, cov_peak
from analysis.methods.fcb_inverted_v import InvertedVResult, inverted_v
from analysis.methods.fcb_jump import JumpRuleResult, jump_rule
from analysis.report.tools import Report, finish_level_grid, fmt, level_grid
from silo_io.residence_table import ResidenceTable


@dataclass(frozen=True)
class _Context:
    """What every figure of one data set's section shares: the report, the table, its levels and distances, the times and the display units."""

    rep: object
    tag: object
    label: object
    figs: object
    table: object
    levels: object
    z: object
    dist: object
    t_all: object
    unit: object
    unit_name: object
    time_unit: object
    time_scale: object
    ncols: object
    nrows: object


def _mean_curves(
    ax,
    table: ResidenceTable,
    x: np.ndarray,
    t: np.ndarray,
    levels,
    unit: float,
    xlabel: str,
    ylabel: str,
) -> None:
    """Per level, the mean of ``t`` at each distinct ``x`` (NaN x skipped), one curve a level."""
    for lv in levels:
        m = (table.level == lv) & np.isfinite(x)
        xs = np.unique(x[m])
        ax.plot(unit * xs, [t[m][x[m] == v].mean() for v in xs], "o-", ms=4, label=f"level {lv}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)


def fcb_methods(
    table: ResidenceTable, total_time_s: float
) -> dict[str, JumpRuleResult | InvertedVResult | CovPeakResult]:
    """The three FCB methods on one table.

    Parameters
    ----------
    table : the markers
    total_time_s : the whole discharge [s]

    Returns
    -------
    dict
        method name -> its result: ``"jump rule"``, ``"inverted V"``, ``"CoV peak"``
    """
    return {
        "jump rule": jump_rule(table, total_time_s),
        "inverted V": inverted_v(table, total_time_s),
        "CoV peak": cov_peak(table),
    }


@dataclass(frozen=True)
class FcbColumn:
    """One method's FCB on one branch, per level (each (n_levels,) [m from the outlet axis]).

    Attributes
    ----------
    fcb_m : the FCB (NaN: no answer)
    lo_m, hi_m : its interval: the last marker inside and the first outside the channel (jump
        rule, inverted V), the CoV peak's band
    no_answer : the levels without an answer
    diff_m : ``|fcb| - measured`` (NaN where no measured FCB is given at the level)
    """

    fcb_m: np.ndarray
    lo_m: np.ndarray
    hi_m: np.ndarray
    no_answer: list
    diff_m: np.ndarray


@dataclass(frozen=True)
class DatasetFcb:
    """The three FCB methods on one data set, computed once; :func:`render_dataset` writes
    the section from it alone.

    Attributes
    ----------
    z_m : (n_levels,) level heights [m]
    measured_m : (n_levels,) the measured FCB at each level [m] (NaN where none is given)
    methods : method name -> its result (:func:`fcb_methods`)
    columns : ``"method"`` or ``"method (branch)"`` -> :class:`FcbColumn`
    """

    z_m: np.ndarray
    measured_m: np.ndarray
    methods: dict
    columns: dict

    def to_dict(self) -> dict[str, Any]:
        """``report.json``'s entry.

        Returns
        -------
        dict
            ``{"z_m", "methods": {column: FcbColumn's fields}}``
        """
        return {"z_m": self.z_m, "methods": {k: asdict(v) for k, v in self.columns.items()}}


def compute_dataset(
    table: ResidenceTable,
    total_time_s: float,
    measured: tuple[np.ndarray, np.ndarray] | None = None,
) -> DatasetFcb:
    """The FCB of every method per level with its interval, against a measured FCB where given:
    the numbers of :func:`dataset_section`.

    Parameters
    ----------
    table : the markers
    total_time_s : the whole discharge [s]
    measured : (z [m], FCB [m]) to compare with

    Returns
    -------
    DatasetFcb
    """
    res = fcb_methods(table, total_time_s)
    _, z = level_heights(table)
    meas_at = np.full(len(z), np.nan)
    if measured is not None:
        for i, zz in enumerate(z):
            hit = np.isclose(measured[0], zz)
            meas_at[i] = measured[1][hit][0] if hit.any() else np.nan
    columns = {}
    for name, r in res.items():
        for branch, f in r.fcb_m.items():
            col = name if len(r.fcb_m) == 1 else f"{name} ({branch})"
            columns[col] = FcbColumn(
                fcb_m=f,
                lo_m=getattr(r, "inner_m", getattr(r, "band_lo_m", {})).get(branch),
                hi_m=getattr(r, "outer_m", getattr(r, "band_hi_m", {})).get(branch),
                no_answer=r.no_answer[branch],
                diff_m=np.abs(f) - meas_at,
            )
    return DatasetFcb(z_m=z, measured_m=meas_at, methods=res, columns=columns)


def dataset_section(
    rep: Report,
    key: str,
    label: str,
    table: ResidenceTable,
    total_time_s: float,
    figs: dict[str, str],
    **display,
) -> DatasetFcb:
    """Compute (:func:`compute_dataset`) and write (:func:`render_dataset`) one data set's
    section; the result is also kept in ``rep.numbers["datasets"][key]``.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    key : the data set's key (``report.json``, figure names)
    label : its name in the text
    table : the markers
    total_time_s : the whole discharge [s]
    figs : figure kind (``tests``, ``radial``, ``front``, ``height``, ``zones``, ``cov``,
        ``fcb``) -> the thesis figure it imitates
    **display : :func:`render_dataset`'s keywords (units, ``measured`` (z [m], FCB [m]), which
        the FCB table also compares with, the front wall, the time unit)

    Returns
    -------
    DatasetFcb
    """
    result = compute_dataset(table, total_time_s, display.get("measured"))
    render_dataset(rep, key, label, table, total_time_s, result, figs, **display)
    rep.numbers.setdefault("datasets", {})[key] = result.to_dict()
    return result


def render_dataset(
    rep: Report,
    key: str,
    label: str,
    table: ResidenceTable,
    total_time_s: float,
    result: DatasetFcb,
    figs: dict[str, str],
    *,
    unit: float = 1000.0,
    unit_name: str = "mm",
    measured: tuple[np.ndarray, np.ndarray] | None = None,
    measured_label: str = "measured",
    front_wall=None,
    time_scale: float = 1.0,
    time_unit: str = "s",
) -> None:
    """The figures (the data themselves and the methods' results) and the FCB table of one data
    set, every computed number read from ``result``.

    Parameters
    ----------
    rep : the report being written (:class:`~analysis.report.tools.Report`)
    key, label : the data set's key and name
    table : the markers the figures draw
    total_time_s : the whole discharge [s]
    result : :func:`compute_dataset`'s
    figs : figure kind -> the thesis figure it imitates
    unit, unit_name : the lengths' display factor [1/m] and unit
    measured : (z [m], FCB [m]) drawn and tabled as ``measured_label``
    measured_label : its name
    front_wall : ``front_wall(table)``: each row's signed coordinate along the front wall [m]
        (NaN off the wall)
    time_scale, time_unit : times shown divided by ``time_scale`` [s], in ``time_unit``
    """
    levels, z = level_heights(table)
    ncols, nrows = level_grid(len(levels))
    c = _Context(
        rep,
        key.lower().replace(" ", "_"),
        label,
        figs,
        table,
        levels,
        z,
        distances(table),
        times_or_total(table, total_time_s) / time_scale,
        unit,
        unit_name,
        time_unit,
        time_scale,
        ncols,
        nrows,
    )
    _figure_tests(c)
    _figure_radial(c)
    _figure_front_wall(c, front_wall)
    _figure_height(c, result.methods["inverted V"])
    _figure_zones(c, result.methods["inverted V"])
    _figure_cov(c, result.methods["CoV peak"])
    spec = ".0f" if unit_name == "mm" else ".3f"
    header, rows = _fcb_table(result, measured is not None, measured_label, unit, unit_name, spec)
    rep.md.append(
        f"FCB per level [{unit_name} from the outlet axis]; '-' = no answer at that "
        "level. Methods: `analysis/methods/fcb_jump.py`, `fcb_inverted_v.py`, `fcb_cov.py`."
    )
    rep.md.append("")
    rep.table(header, rows)
    _figure_fcb(c, measured, measured_label, result)


def _fcb_table(result: DatasetFcb, with_measured: bool, measured_label, unit, unit_name, spec):
    """The FCB of every method per level, with its interval and (given a measured FCB) the
    difference: (table header, table rows)."""
    z = result.z_m
    header = ["z [m]"] + ([f"{measured_label} [{unit_name}]"] if with_measured else [])
    rows = [[fmt(zz, ".2f")] for zz in z]
    if with_measured:
        for i in range(len(z)):
            rows[i].append(fmt(result.measured_m[i], spec, unit))
    for col, c in result.columns.items():
        header += [col, "interval"] + (["diff"] if with_measured else [])
        for i in range(len(z)):
            rows[i] += [
                fmt(abs(c.fcb_m[i]), spec, unit),
                f"{fmt(abs(c.lo_m[i]), spec, unit)}-{fmt(abs(c.hi_m[i]), spec, unit)}",
            ]
            if with_measured:
                rows[i].append(fmt(c.diff_m[i], "+" + spec, unit))
    return header, rows


def _figure_tests(c: _Context) -> None:
    """Each test's residence times against the distance from the axis, level by level."""
    figs, table, rep, tag = c.figs, c.table, c.rep, c.tag
    label, ncols, nrows, levels = c.label, c.ncols, c.nrows, c.levels
    dist, unit, t_all, z = c.dist, c.unit, c.t_all, c.z
    unit_name, time_unit = c.unit_name, c.time_unit
    if "tests" in figs and len(table.tests) > 1:
        with rep.figure(
            f"{tag}_tests.png",
            f"{label}: residence time against distance from the "
            f"outlet axis, test by test (cf. Fig. {figs['tests']})",
            size=(3.2 * ncols, 2.6 * nrows),
            ncols=ncols,
            nrows=nrows,
            sharex=True,
        ) as (fig, axes):
            for i, lv in enumerate(levels):
                ax = axes.flat[i]
                for test in table.tests:
                    m = (table.level == lv) & (table.test == test)
                    o = np.argsort(dist[m])
                    ax.plot(unit * dist[m][o], t_all[m][o], "o", ms=3, label=test)
                ax.set_title(f"level {lv} (z = {fmt(z[i], '.2f')} m)", fontsize=8)
            finish_level_grid(
                fig,
                axes,
                len(levels),
                f"distance from outlet axis [{unit_name}]",
                f"residence time [{time_unit}] (never left: total)",
            )


def _figure_radial(c: _Context) -> None:
    """Mean residence time against radius per level."""
    figs, rep, tag, label = c.figs, c.rep, c.tag, c.label
    table, dist, t_all, levels = c.table, c.dist, c.t_all, c.levels
    unit, unit_name, time_unit = c.unit, c.unit_name, c.time_unit
    if "radial" in figs:
        with rep.figure(
            f"{tag}_radial.png",
            f"{label}: mean residence time against distance "
            f"from the outlet axis (cf. Fig. {figs['radial']})",
        ) as (fig, ax):
            _mean_curves(
                ax,
                table,
                dist,
                t_all,
                levels,
                unit,
                f"distance from outlet axis [{unit_name}]",
                f"mean residence time [{time_unit}]",
            )


def _figure_front_wall(c: _Context, front_wall) -> None:
    """Mean residence time along the front-wall diameter."""
    figs, table, rep, tag = c.figs, c.table, c.rep, c.tag
    label, t_all, levels, unit = c.label, c.t_all, c.levels, c.unit
    unit_name, time_unit = c.unit_name, c.time_unit
    if "front" in figs and front_wall is not None:
        x = front_wall(table)
        with rep.figure(
            f"{tag}_front_wall.png",
            f"{label}: residence time along the front wall (cf. Fig. {figs['front']})",
        ) as (fig, ax):
            _mean_curves(
                ax,
                table,
                x,
                t_all,
                levels,
                unit,
                f"position on the front wall [{unit_name}] (0 = silo axis)",
                f"mean residence time [{time_unit}]",
            )


def _figure_height(c: _Context, iv) -> None:
    """The inverted V: residence time against distance, per level, with its lines."""
    figs, rep, tag, label = c.figs, c.rep, c.tag, c.label
    table, t_all, z, time_scale = c.table, c.t_all, c.z, c.time_scale
    time_unit = c.time_unit
    if "height" in figs:
        with rep.figure(
            f"{tag}_inverted_v.png",
            f"{label}: residence time against initial "
            f"height, the two classified bands (cf. Fig. {figs['height']})",
        ) as (fig, ax):
            ax.scatter(table.z_m[iv.core], t_all[iv.core], s=10, label="core (classified)")
            ax.scatter(table.z_m[~iv.core], t_all[~iv.core], s=10, label="feeding zone")
            zz = np.linspace(z.min(), z.max(), 10)
            ax.plot(zz, (iv.core_line[0] + iv.core_line[1] * zz) / time_scale, "C0-")
            ax.plot(zz, (iv.feed_line[0] + iv.feed_line[1] * zz) / time_scale, "C1-")
            ax.set_xlabel("initial height z [m]")
            ax.set_ylabel(f"residence time [{time_unit}]")
            ax.legend(fontsize=8)


def _figure_zones(c: _Context, iv) -> None:
    """The zones of the inverted V against height."""
    figs, rep, tag, label = c.figs, c.rep, c.tag, c.label
    levels, dist, table, unit = c.levels, c.dist, c.table, c.unit
    z, unit_name = c.z, c.unit_name
    if "zones" in figs:
        with rep.figure(
            f"{tag}_zones.png",
            f"{label}: tracers in the two flow zones, and the "
            f"inverted-V FCB (cf. Fig. {figs['zones']})",
            size=(6, 6),
        ) as (fig, ax):
            frac = {}
            for lv in levels:
                for d in np.unique(dist[table.level == lv]):
                    m = (table.level == lv) & (dist == d)
                    frac[(lv, d)] = iv.core[m].mean()
            pts = np.array(
                [(unit * d, table.z_m[table.level == lv][0], f) for (lv, d), f in frac.items()]
            )
            sc = ax.scatter(
                pts[:, 0], pts[:, 1], c=pts[:, 2], cmap="coolwarm_r", vmin=0, vmax=1, s=30
            )
            fig.colorbar(sc, ax=ax, label="share of the pooled tracers classified core")
            for name, f in iv.fcb_m.items():
                ax.plot(unit * np.abs(f), z, "k--", label=f"inverted-V FCB ({name})")
            ax.set_xlabel(f"distance from outlet axis [{unit_name}]")
            ax.set_ylabel("z [m]")
            ax.legend(fontsize=8)


def _figure_cov(c: _Context, cp) -> None:
    """The CoV of the times against distance, per level."""
    figs, rep, tag, label = c.figs, c.rep, c.tag, c.label
    levels, unit, unit_name = c.levels, c.unit, c.unit_name
    if "cov" in figs:
        with rep.figure(
            f"{tag}_cov.png",
            f"{label}: CoV of the pooled residence times against distance (cf. Fig. {figs['cov']})",
        ) as (fig, ax):
            for (r, c), lv in zip(next(iter(cp.cov.values())), levels):
                ax.plot(unit * r, c, "o-", ms=4, label=f"level {lv}")
            ax.set_xlabel(f"distance from outlet axis [{unit_name}]")
            ax.set_ylabel("coefficient of variation [%]")
            ax.legend(fontsize=7)
            ax.grid(alpha=0.3)


def _figure_fcb(c: _Context, measured, measured_label, result: DatasetFcb) -> None:
    """The three FCB rules against height, with the measured FCB."""
    figs, rep, tag, label = c.figs, c.rep, c.tag, c.label
    unit, z, unit_name = c.unit, c.z, c.unit_name
    if "fcb" in figs:
        with rep.figure(
            f"{tag}_fcb.png",
            f"{label}: FCB by the three methods (cf. Fig. {figs['fcb']})",
            size=(6, 6),
        ) as (fig, ax):
            if measured is not None:
                ax.plot(unit * measured[1], measured[0], "ks-", label=measured_label)
            for (name, m), mk in zip(result.columns.items(), "o^dv<>"):
                f = np.abs(m.fcb_m)
                if name.startswith("CoV"):
                    ax.errorbar(
                        unit * f,
                        z,
                        xerr=unit * (np.abs(m.hi_m) - np.abs(m.lo_m)) / 2,
                        fmt=mk,
                        capsize=3,
                        label=f"{name} (band)",
                    )
                else:
                    ax.plot(unit * f, z, mk + "--", label=name)
            ax.set_xlabel(f"FCB distance from the outlet axis [{unit_name}]")
            ax.set_ylabel("z [m]")
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
