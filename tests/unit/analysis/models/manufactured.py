"""Residence-time tables made from model predictions, for the fits' and the posterior's tests."""

import numpy as np

from silo_io.residence_table import ResidenceTable


def residence_table(geometry_header: dict, experiment: dict, s, z, t) -> ResidenceTable:
    """One test ``M``: a row per marker at offset ``s`` [m], height ``z`` [m] (level = 10 z)
    with time ``t`` [s] (NaN: never left)."""
    rows = [
        {
            "test": "M",
            "level": int(round(zz * 10)),
            "z_m": zz,
            "offset_m": ss,
            "tracer": i + 1,
            "residence_s": None if not np.isfinite(tt) else tt,
        }
        for i, (ss, zz, tt) in enumerate(zip(s, z, t))
    ]
    return ResidenceTable.from_rows(rows, geometry=geometry_header, experiment=experiment)
