"""Truth read from a run's log (analysis.validation.truth_extract): the measured kinematic constant."""

import math

import numpy as np
import pytest

from analysis.validation.truth_extract import B_truth
from silo_io.run_log import RunLog
from silo_io.summary import KinematicB
from tests.summaries import summary


def _log(B_mm, se_mm):
    log = RunLog()
    B = tuple(math.nan if b is None else b / 1e3 for b in B_mm)
    se = tuple(math.nan if s is None else s / 1e3 for s in se_mm)
    log.summary = summary(kinematic_B=KinematicB(B, B, se, (10,) * len(B)))
    return log


def test_B_truth_ignores_plug_flow_rows():
    """Rows whose regression does not resolve B (|B| <= 2 stderr: plug flow, u and dw/dx both
    ~0) are left out; the median of the rest is the truth. The numbers are the shape of the
    tall silo's B(z): 13-50 mm in the converging zone, noise about 0 above."""
    B = [13.0, 21.0, 35.0, 44.0, 51.0, 41.0, 28.0, 0.4, -0.6, 0.1, 0.9, -0.2, 0.3, None]
    se = [2.0, 3.0, 5.0, 6.0, 6.0, 4.0, 4.0, 2.0, 3.0, 0.5, 1.0, 1.5, 1.0, None]
    assert B_truth(_log(B, se)) == pytest.approx(35e-3, rel=1e-12)
    # the plain median over every row would be pulled down to the plug rows'
    assert np.nanmedian(np.array([np.nan if b is None else b for b in B])) < 25.0
    assert math.isnan(B_truth(_log([0.1, -0.2], [1.0, 1.0])))
