"""Figures of one simulated run, drawn from its MCAP log (no simulator needed).

:func:`plot_run` writes a four-panel overview: the settled bed with the template tracers,
a frame of the discharge with the three ground-truth flow channel boundaries over the speed
field, the final dead zone with its measured angle of repose, and the discharge record
(particles out against time, with the steady-rate fit).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

from silo_io.mcap_contract import nan_array  # noqa: E402
from silo_io.run_log import RunLog, read_run  # noqa: E402

_FCB_STYLE = {
    "displacement": ("tab:red", "-"),
    "relative_speed": ("tab:blue", "--"),
    "absolute_speed": ("tab:green", ":"),
}


def _disks(ax, p: dict, colour) -> None:
    d = 2 * p["radius_m"]
    ax.add_collection(
        EllipseCollection(
            d,
            d,
            np.zeros_like(d),
            units="xy",
            offsets=np.c_[p["x_m"], p["z_m"]],
            offset_transform=ax.transData,
            facecolors=colour,
            edgecolors="none",
        )
    )


def _outline(ax, log: RunLog) -> None:
    for (x0, z0), (x1, z1) in log.geometry.get("segments_m", []):
        ax.plot([x0, x1], [z0, z1], color="k", lw=1.5)
    ax.set_aspect("equal")
    ax.set_xlim(-0.02 * log.geometry["width_m"], 1.02 * log.geometry["width_m"])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")


def plot_run(log: RunLog | str | Path, out_png: str | Path) -> Path:
    """Write the overview figure of a run.

    Parameters
    ----------
    log : the run's log, or its MCAP path
    out_png : the PNG to write

    Returns
    -------
    pathlib.Path
        ``out_png``
    """
    if not isinstance(log, RunLog):
        log = read_run(log)
    out_png = Path(out_png)
    fig, axes = plt.subplots(2, 2, figsize=(12, 10))
    top = max(float(np.max(log.particles[0]["z_m"] + log.particles[0]["radius_m"])) * 1.05, 0.05)
    _settled_panel(axes[0, 0], log, top)
    _flow_panel(fig, axes[0, 1], log, top)
    _dead_zone_panel(axes[1, 0], log, top)
    _discharge_panel(axes[1, 1], log)
    fig.suptitle(f"{log.scenario.get('name', '')}, seed {log.seed}")
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


def _settled_panel(ax, log: RunLog, top: float) -> None:
    """The settled bed with the template's tracers."""
    _disks(ax, log.particles[0], "0.8")
    tr = [t for t in log.tracers if t.get("id") is not None]
    ax.scatter(
        [t["x0_m"] for t in tr],
        [t["z0_m"] for t in tr],
        s=12,
        c="tab:red",
        label=f"{len(tr)} tracers",
    )
    _outline(ax, log)
    ax.set_ylim(-0.02 * top, top)
    ax.set_title("settled bed and tracer template")
    ax.legend(loc="upper right", fontsize=8)


def _flow_panel(fig, ax, log: RunLog, top: float) -> None:
    """A third of the way through the discharge: speed field and the three truth FCBs."""
    k = _mid_frame(log)
    p = log.particles[k]
    speed = np.hypot(p["vx_m_s"], p["vz_m_s"])
    d = 2 * p["radius_m"]
    col = EllipseCollection(
        d,
        d,
        np.zeros_like(d),
        units="xy",
        offsets=np.c_[p["x_m"], p["z_m"]],
        offset_transform=ax.transData,
        array=np.log10(speed + 1e-4),
        cmap="viridis",
        edgecolors="none",
    )
    ax.add_collection(col)
    fig.colorbar(col, ax=ax, label="log10 speed [m/s]", shrink=0.8)
    fcb = log.fcb[k] if k < len(log.fcb) else None
    if fcb is not None:
        z = nan_array(fcb["z_m"])
        for name, (c, ls) in _FCB_STYLE.items():
            dfn = fcb["definitions"][name]
            for side in ("left_m", "right_m"):
                ax.plot(
                    nan_array(dfn[side]),
                    z,
                    color=c,
                    ls=ls,
                    lw=1.5,
                    label=name.replace("_", " ") if side == "left_m" else None,
                )
    _outline(ax, log)
    ax.set_ylim(-0.02 * top, top)
    ax.set_title(f"t = {p['t_s']:.1f} s: truth FCB by three definitions")
    ax.legend(loc="upper right", fontsize=8)


def _dead_zone_panel(ax, log: RunLog, top: float) -> None:
    """The final state with the measured angle of repose on each side."""
    _disks(ax, log.particles[-1], "0.6")
    _outline(ax, log)
    s = log.summary
    g = log.geometry
    for side, x_edge, x_wall in (
        ("left", g["outlet_left_m"], 0.0),
        ("right", g["outlet_right_m"], g["width_m"]),
    ):
        ang = getattr(s.angle_of_repose, f"{side}_deg") if s else None
        if ang is not None and np.isfinite(ang):
            h = abs(x_wall - x_edge) * math.tan(math.radians(ang))
            ax.plot([x_edge, x_wall], [0, h], color="tab:orange", lw=2)
            ax.text(
                (x_edge + x_wall) / 2,
                h / 2 + 0.02 * top,
                f"{ang:.1f}\u00b0",
                color="tab:orange",
                ha="center",
            )
    ax.set_ylim(-0.02 * top, top)
    tgt = s.angle_of_repose_target_deg if s else None
    ax.set_title(f"final state: dead zone (target {tgt}\u00b0)" if tgt else "final state")


def _discharge_panel(ax, log: RunLog) -> None:
    """Particles out against time, with the summary's steady-rate fit."""
    s = log.summary
    t = np.sort(log.exits["t_s"])
    ax.plot(t, np.arange(1, len(t) + 1), color="k", lw=1, label="particles out")
    if s and s.discharge_rate_particles_per_s and len(t) > 10:
        a, b = int(0.1 * len(t)), int(0.9 * len(t))
        rate = s.discharge_rate_particles_per_s
        # the summary's fit (linear regression over the middle 80 % of the exits)
        n = np.arange(a, b) + 1
        icpt = float(np.mean(n) - rate * np.mean(t[a:b]))
        ax.plot(
            t[[a, b - 1]],
            icpt + rate * t[[a, b - 1]],
            color="tab:orange",
            lw=2,
            label=f"steady rate {rate:.0f} /s, R\u00b2 = {s.discharge_rate_r2:.4f}",
        )
    ax.set_xlabel("time since opening [s]")
    ax.set_ylabel("particles discharged")
    ax.set_title("discharge record")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)


def _mid_frame(log: RunLog) -> int:
    """The frame at which a third of the eventual discharge has left."""
    total = log.discharge[-1]["discharged"] if log.discharge else 0
    for k, rec in enumerate(log.discharge):
        if rec["discharged"] >= total / 3:
            return min(k, len(log.particles) - 1)
    return len(log.particles) // 2
