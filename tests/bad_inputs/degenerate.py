"""Degenerate tables handed to the analysis methods."""

from __future__ import annotations

import math

from tests.bad_inputs.case import Case


def analysis_cases() -> list[Case]:
    from analysis.core.tracer_groups import AnalysisInputError

    def table(times, offsets=None):
        import numpy as np

        from silo_io.experiment import Experiment
        from silo_io.residence_table import ResidenceTable, geometry_dict

        offsets = np.linspace(-0.15, 0.15, len(times)) if offsets is None else offsets
        rows = [
            {
                "test": "a",
                "level": 1,
                "z_m": 0.05,
                "offset_m": float(x),
                "tracer": i + 1,
                "residence_s": t,
            }
            for i, (x, t) in enumerate(zip(offsets, times))
        ]
        return ResidenceTable.from_rows(
            rows,
            geometry=geometry_dict("planar", width_m=0.4, outlet_centre_m=0.2),
            experiment=Experiment(discharge_time_s=8.0),
        )

    def case(cid, fn, expect):
        return Case(
            f"analysis:{cid}", lambda tmp: fn, expect, error=(AnalysisInputError, ValueError)
        )

    from analysis.methods.fcb_cov import cov_peak
    from analysis.methods.fcb_inverted_v import inverted_v
    from analysis.methods.fcb_jump import jump_rule
    from analysis.models.kinematic_fit import centre_line_B, fit_engineering_model

    return [
        case("jump empty", lambda: jump_rule(table([]), 8.0), r"jump rule: the table has no rows"),
        case(
            "jump all blank",
            lambda: jump_rule(table([None] * 5), 8.0),
            r"jump rule: none of the table's 5",
        ),
        case(
            "jump T nan",
            lambda: jump_rule(table([1.0, 2.0]), math.nan),
            r"jump rule: total discharge time nan",
        ),
        case(
            "jump T negative",
            lambda: jump_rule(table([1.0, 2.0]), -8.0),
            r"expected a finite time > 0",
        ),
        case(
            "jump T in minutes",
            lambda: jump_rule(table([60.0, 120.0]), 2.0),
            r"shorter than the longest",
        ),
        case(
            "inverted V one distance",
            lambda: inverted_v(table([1.0]), 8.0),
            r"inverted V: markers at 1 distance",
        ),
        case(
            "inverted V empty",
            lambda: inverted_v(table([]), 8.0),
            r"inverted V: the table has no rows",
        ),
        case(
            "CoV all blank", lambda: cov_peak(table([None] * 3)), r"CoV peak: none of the table's 3"
        ),
        case(
            "engineering fit empty",
            lambda: fit_engineering_model(table([])),
            r"engineering-model fit: the table has no rows",
        ),
        case(
            "centre-line B all blank",
            lambda: centre_line_B(table([None] * 4)),
            r"centre-line B: none",
        ),
    ]
