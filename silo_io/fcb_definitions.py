"""The truth FCB's threshold sweep: one definition per kind and threshold, for the simulator
that writes it (``/truth/fcb``'s ``sweep``) and the scorer that reads it.

The three headline definitions of :data:`silo_io.mcap_contract.FCB_DEFINITIONS` each fix one
threshold. What a method's FCB estimates is better said as the threshold whose contour it
tracks, so the simulator also logs the boundary at a sweep of thresholds of four kinds:

``relative_speed@f``
    speed above a share ``f`` of the speed of the outlet-axis cell in the same row [-];
    ``relative_speed@0.01`` is the headline ``relative_speed``.
``absolute_speed@v``
    speed above ``v`` mean diameters per second [d/s]; ``absolute_speed@1`` is the headline
    ``absolute_speed``.
``mean_speed@c``
    speed above a share ``c`` of the silo's mean downward speed, the bulk discharge rate over
    the plan area (planar: the rate per unit depth over the width), the rate measured over the
    last second [-]. Under the kinematic model's similarity a field scales with that speed, so
    this is the fixed-speed threshold that carries between silos of one geometry that drain at
    different rates; the thesis's traced FCB is such a contour (:data:`TRACED_EQUIVALENT`).
    Between a planar bed and a half cylinder it does not carry: the half cylinder's axis runs
    at 12.5 times its mean speed at mid height, a planar bed's at 4-5 times
    (docs/thesis_question.md).
``moved@W``
    more than half of the cell's particles moved more than one mean diameter in the last
    ``W`` seconds [s] (since the outlet opened, while the discharge is younger than ``W``).
    This is what an observer sees who compares the bed at one stoppage with the bed a short
    while before (Zhang 1997, §3.4.2: the FCB traced by eye through the front wall during
    stoppages); in a steady field it is close to ``absolute_speed@(1/W)``, but it integrates
    the motion over the window instead of reading one instant's velocities.

Each boundary is found by the headline's rule (:func:`dem.truth.boundary_by_threshold`): from
the axis cell outwards to the first cell that is not flowing, half a cell's resolution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

KINDS = ("relative_speed", "absolute_speed", "mean_speed", "moved")


@dataclass(frozen=True)
class FcbDefinition:
    """One truth definition of the sweep.

    Attributes
    ----------
    kind : one of :data:`KINDS`
    value : its threshold: a share of the axis speed [-], a speed [d/s] or a window [s]
    """

    kind: str
    value: float

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"FCB definition kind {self.kind!r}: expected one of {KINDS}")
        if not (math.isfinite(self.value) and self.value > 0):
            raise ValueError(f"FCB definition {self.kind}: threshold {self.value!r}, expected > 0")
        if self.kind == "relative_speed" and self.value >= 1:
            raise ValueError(f"relative_speed threshold {self.value}: expected a share below 1")

    @property
    def name(self) -> str:
        """``kind@value`` (e.g. ``relative_speed@0.05``), the key in logs and scorecards."""
        return f"{self.kind}@{self.value:g}"

    @property
    def label(self) -> str:
        """A reader's label: ``5 % of the axis speed``, ``0.5 d/s``, ``moved 1 d in 2 s``."""
        if self.kind == "relative_speed":
            return f"{100 * self.value:g} % of the axis speed"
        if self.kind == "absolute_speed":
            return f"{self.value:g} d/s"
        if self.kind == "mean_speed":
            return f"{self.value:g} x the mean downward speed"
        return f"moved 1 d in {self.value:g} s"

    def speed_d_per_s(self) -> float:
        """The absolute speed this definition stands for.

        Returns
        -------
        float
            [d/s]: ``moved@W`` stands for ``1 / W``; a share of the axis or the mean speed
            for none (NaN)
        """
        if self.kind == "absolute_speed":
            return self.value
        if self.kind == "moved":
            return 1.0 / self.value
        return math.nan


def parse(name: str) -> FcbDefinition:
    """The definition named ``kind@value``.

    Parameters
    ----------
    name : e.g. ``relative_speed@0.05``

    Returns
    -------
    FcbDefinition

    Raises
    ------
    ValueError
        one line naming the name and the form expected
    """
    kind, sep, value = str(name).partition("@")
    try:
        v = float(value)
    except ValueError:
        v = math.nan
    if not sep or not math.isfinite(v):
        raise ValueError(f"FCB definition {name!r}: expected kind@threshold, kind one of {KINDS}")
    return FcbDefinition(kind, v)


#: Shares of the axis speed [-] (the headline is 0.01).
SPEED_FRACTIONS = (0.005, 0.01, 0.02, 0.05, 0.1, 0.2)
#: Absolute speeds [d/s] (the headline is 1).
SPEEDS_D_PER_S = (0.1, 0.2, 0.4, 1.0, 2.0, 5.0)
#: Shares of the mean downward speed [-].
MEAN_SPEED_FRACTIONS = (0.1, 0.25, 0.5, 0.7, 1.0, 2.0)
#: Displacement windows [s]: one diameter in W seconds, 1 to 0.1 d/s on average.
WINDOWS_S = (1.0, 2.5, 5.0, 10.0)

#: The truth that matches how the thesis's FCB (Table 3.6) was obtained: solid seen moving by
#: eye through the front wall and traced at each stoppage (§3.4.2, §3.5.4), a fixed speed
#: rather than a share of the axis speed. Through the thesis's own fitted kinematic field, the
#: absolute speed that fits Table 3.6 best is 2.0 mm/s (B = 7.03 mm; 1.8-2.7 mm/s over
#: B = 6.6-8.4 mm), 0.68 (0.60-0.89) of the half cylinder's mean downward speed of 3.0 mm/s,
#: and it fits better than any share of the axis speed (docs/thesis_data.md, "What Table 3.6
#: traced"). As a share of the mean speed it carries to a silo of the same geometry that
#: drains 40 times faster, where a speed in mm/s would not.
TRACED_EQUIVALENT = FcbDefinition("mean_speed", 0.7)

#: Every definition of the sweep, in the order logged.
SWEEP = (
    tuple(FcbDefinition("relative_speed", f) for f in SPEED_FRACTIONS)
    + tuple(FcbDefinition("absolute_speed", v) for v in SPEEDS_D_PER_S)
    + tuple(FcbDefinition("mean_speed", c) for c in MEAN_SPEED_FRACTIONS)
    + tuple(FcbDefinition("moved", w) for w in WINDOWS_S)
)


def of_kind(kind: str) -> tuple[FcbDefinition, ...]:
    """The sweep's definitions of one kind, by rising threshold.

    Parameters
    ----------
    kind : one of :data:`KINDS`

    Returns
    -------
    tuple of FcbDefinition
    """
    return tuple(sorted((d for d in SWEEP if d.kind == kind), key=lambda d: d.value))
