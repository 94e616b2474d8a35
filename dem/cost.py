"""What a run will cost, estimated before it starts (issue 12 item 3).

``estimate(scenario)`` gives the particle count, the steps (fill-settle limit plus the
discharge limit, so an upper bound), particle-steps, the memory of the truth grid (one frame
of four float fields plus the per-frame means kept for B(z)) and the log size (particles and
fields per frame, zstd at about half). ``refusal(cost, reference)`` names the key to change
when a run is far beyond this machine: more than :data:`MAX_PARTICLE_STEPS_FACTOR` times the
reference scenario's particle-steps, a grid over :data:`MAX_GRID_BYTES`, or a time step
below :data:`MIN_TIME_STEP_S`. ``silo run`` and ``silo validate`` print the estimate and
refuse unless ``--force``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Refused above this many times the default scenario's particle-steps.
MAX_PARTICLE_STEPS_FACTOR = 100.0
#: Truth-grid memory refused above this [bytes] (the machine has 24 GiB).
MAX_GRID_BYTES = 4 * 2**30
#: A time step below this [s] is refused (10^5 steps a simulated second).
MIN_TIME_STEP_S = 1e-5


@dataclass(frozen=True)
class Cost:
    particles: int
    steps: int  #: upper bound: settle limit + discharge limit over the time step
    frames: int
    grid_cells: int
    grid_bytes: float  #: [bytes]
    log_bytes: float  #: [bytes], rough

    @property
    def particle_steps(self) -> float:
        return float(self.particles) * self.steps

    def line(self) -> str:
        """The estimate in one line, for the log.

        Returns
        -------
        str
        """
        return (
            f"cost estimate: {self.particles:,} particles x up to {self.steps:,} steps = "
            f"{self.particle_steps:.2g} particle-steps; truth grid {self.grid_cells:,} cells "
            f"({self.grid_bytes / 2**20:.0f} MiB); log about {self.log_bytes / 2**20:.0f} MiB"
        )


def estimate(scenario) -> Cost:
    """What a scenario's run will cost: particles, steps (an upper bound), frames, the truth grid
    and the log's size.

    Parameters
    ----------
    scenario : the scenario (:class:`silo_io.scenario.Scenario`)

    Returns
    -------
    Cost
    """
    g, m, f = scenario.geometry, scenario.material, scenario.filling
    n = f.count_for(g, m)
    dt = scenario.numerics.time_step_s
    t = f.settle_time_limit_s + scenario.discharge.time_limit_s
    if f.method == "concentric":
        t += n / f.pour_rate_particles_per_s
    steps = int(math.ceil(t / dt))
    frames = int(math.ceil(scenario.discharge.time_limit_s * scenario.logging.frame_rate_hz)) + 1
    cell = scenario.cell_m
    cells = max(1, round(g.width_m / cell)) * max(1, math.ceil(g.height_m * 1.2 / cell))
    grid = cells * 8 * (6 + 3 * frames)  # one frame's fields + the means kept for B(z)
    log = (
        frames
        * (n * 6 * 4 * scenario.logging.particles + cells * 4 * 4 * scenario.logging.fields)
        / 2
    )
    return Cost(n, steps, frames, cells, float(grid), float(log))


def refusal(cost: Cost, reference: Cost, time_step_s: float) -> str | None:
    """Why a run is refused (naming the key to change), if it is.

    Parameters
    ----------
    cost : the run's estimate
    reference : the reference scenario's estimate (the module docstring's limits are multiples
        of it)
    time_step_s : the scenario's time step [s]

    Returns
    -------
    str or None
        the one-line reason; None when the run may go ahead
    """
    if time_step_s < MIN_TIME_STEP_S:
        return (
            f"[numerics].time_step_s = {time_step_s:g} s is below {MIN_TIME_STEP_S:g} s "
            f"({cost.steps:,} steps)"
        )
    if cost.particle_steps > MAX_PARTICLE_STEPS_FACTOR * reference.particle_steps:
        return (
            f"{cost.particle_steps:.2g} particle-steps is "
            f"{cost.particle_steps / reference.particle_steps:.0f} times the default "
            f"scenario's (limit {MAX_PARTICLE_STEPS_FACTOR:.0f}); reduce "
            f"[filling].fill_height_m / [geometry].width_m or [discharge].time_limit_s"
        )
    if cost.grid_bytes > MAX_GRID_BYTES:
        return (
            f"the truth grid needs {cost.grid_bytes / 2**30:.1f} GiB; raise "
            f"[logging].field_cell_m or lower [logging].frame_rate_hz"
        )
    return None
