"""A run summary for tests that need one without a simulation (:mod:`silo_io.summary`)."""

import math

from silo_io.summary import KinematicB, ReposeAngles, RunSummary

_NAN = math.nan


def summary(**changes) -> RunSummary:
    """A summary of a made-up run of 1,000 particles (numbers of the tiny scenario's order),
    with ``changes``."""
    base = RunSummary(
        scenario="made-up",
        seed=1,
        particles_filled=1000,
        particles_discharged=900,
        particles_remaining=100,
        discharge_time_s=3.0,
        simulated_time_s=5.0,
        discharge_rate_particles_per_s=300.0,
        discharge_rate_m2_per_s=0.02,
        discharge_rate_r2=0.999,
        angle_of_repose_deg=33.0,
        angle_of_repose_target_deg=34.0,
        angle_of_repose=ReposeAngles(32.0, 34.0, 30.0, 31.0, 0.9, 0.8, 33.0),
        remaining_area_fraction=0.1,
        fill_height_m=0.2,
        settle_time_s=1.0,
        settle_rms_speed_m_per_s=0.001,
        settled=True,
        packing_fraction_initial=0.85,
        kinematic_B=KinematicB((0.05, 0.1), (0.01, _NAN), (0.001, _NAN), (12, 3)),
        sim_steps=8000,
        fill_wall_time_s=2.0,
        discharge_wall_time_s=3.0,
        step_wall_time_s=4.0,
    )
    return base.replace(**changes)
