"""Bad run logs, residence-time tables and experiment files."""

from __future__ import annotations

from pathlib import Path

from tests.bad_inputs.case import Case


def _log_case(
    cid: str, content: bytes | None, expect: str, command: str = "inspect", status: int = 2
) -> Case:
    def make(tmp: Path):
        f = tmp / "run.mcap"
        if content is not None:
            f.write_bytes(content)
        argv = [command, str(f)]
        return argv + (["--out", str(tmp / "o")] if command == "regime" else [])

    return Case(f"log:{command}:{cid}", make, expect, status)


def log_cases() -> list[Case]:
    magic = b"\x89MCAP0\r\n"
    cases = []
    for command in ("inspect", "regime"):
        bad_status = 1 if command == "inspect" else 2
        cases += [
            _log_case("empty", b"", r"run\.mcap: (not an MCAP|CORRUPTED)", command, bad_status),
            _log_case(
                "text", b"hello world\n", r"not an MCAP run log|CORRUPTED", command, bad_status
            ),
            _log_case(
                "png",
                b"\x89PNG\r\n\x1a\n" + bytes(100),
                r"not an MCAP run log|CORRUPTED",
                command,
                bad_status,
            ),
            _log_case("magic only", magic, r"run\.mcap", command, bad_status),
            _log_case(
                "magic and junk", magic + bytes(range(256)) * 4, r"run\.mcap", command, bad_status
            ),
            _log_case("missing", None, r"no such run log", command),
        ]
    return cases


_HEADER = (
    '# geometry: {"kind": "planar", "width_m": 0.4, "outlet_centre_m": 0.2}\n'
    '# experiment: {"discharge_time_s": 10.0}\n'
)
_COLS = "test,level,z_m,offset_m,tracer,residence_s\n"
_ROW = "a,1,0.05,0.0,1,2.5\n"


def _table_case(cid: str, text: str | bytes | None, expect: str) -> Case:
    def make(tmp: Path):
        from silo_io.residence_table import read_table

        f = tmp / "t.csv"
        if text is not None:
            (f.write_bytes if isinstance(text, bytes) else f.write_text)(text)
        return lambda: read_table(f)

    from silo_io.residence_table import TableError

    return Case(f"table:{cid}", make, expect, error=(TableError, OSError, UnicodeDecodeError))


def table_cases() -> list[Case]:
    row = lambda **kw: (
        ",".join(
            str(kw.get(k, v))
            for k, v in zip(_COLS.strip().split(","), _ROW.strip().split(","))  # noqa: E731
        )
        + "\n"
    )
    return [
        _table_case("empty file", "", r"t\.csv: expected a header row"),
        _table_case("binary", b"\x00\xff\xfe", r"t\.csv|UTF-8|utf-8"),
        _table_case(
            "duplicate column",
            _HEADER + "test,level,z_m,z_m,offset_m,tracer,residence_s\n",
            r"column\(s\) z_m given twice",
        ),
        _table_case(
            "missing column",
            _HEADER + "test,level,z_m,offset_m,tracer\n" + "a,1,0.05,0,1\n",
            r"missing column\(s\) residence_s",
        ),
        _table_case(
            "unit in mm",
            _HEADER + "test,level,z_mm,offset_m,tracer,residence_s\n",
            r"z_mm: wrong unit",
        ),
        _table_case(
            "text cell", _HEADER + _COLS + row(z_m="high"), r"row \d+, column z_m: expected"
        ),
        _table_case(
            "nan cell", _HEADER + _COLS + row(offset_m="nan"), r"column offset_m: expected a finite"
        ),
        _table_case(
            "inf time",
            _HEADER + _COLS + row(residence_s="inf"),
            r"column residence_s: expected a finite",
        ),
        _table_case(
            "zero time",
            _HEADER + _COLS + row(residence_s="0"),
            r"column residence_s: expected a time > 0",
        ),
        _table_case(
            "negative time",
            _HEADER + _COLS + row(residence_s="-2"),
            r"column residence_s: expected a time > 0",
        ),
        _table_case(
            "time far beyond",
            _HEADER + _COLS + row(residence_s="500"),
            r"column residence_s: .*beyond",
        ),
        _table_case(
            "negative height",
            _HEADER + _COLS + row(z_m="-0.1"),
            r"column z_m: expected a height >= 0",
        ),
        _table_case(
            "tracer 0",
            _HEADER + _COLS + row(tracer="0"),
            r"column tracer: expected an integer >= 1",
        ),
        _table_case("level 1.5", _HEADER + _COLS + row(level="1.5"), r"column level: expected"),
        _table_case(
            "short row", _HEADER + _COLS + "a,1,0.05\n", r"row \d+: expected 6 cells, got 3"
        ),
        _table_case(
            "offset outside", _HEADER + _COLS + row(offset_m="0.35"), r"column offset_m: expected"
        ),
        _table_case(
            "geometry not JSON",
            "# geometry: {kind: planar\n" + _COLS,
            r"header 'geometry': expected JSON",
        ),
        _table_case(
            "geometry a list",
            "# geometry: [1, 2]\n" + _COLS,
            r"header 'geometry': expected a JSON object",
        ),
        _table_case(
            "experiment not JSON",
            '# experiment: {"a":\n' + _COLS,
            r"header 'experiment': expected JSON",
        ),
        _table_case(
            "experiment bad key",
            '# experiment: {"colour": 1}\n' + _COLS,
            r"experiment key 'colour'",
        ),
        _table_case(
            "rows count short", "# rows: 3\n" + _HEADER + _COLS + _ROW, r"header 'rows' says 3 rows"
        ),
        _table_case("missing file", None, r"t\.csv"),
        _table_case("header only, wrong names", "a,b,c\n1,2,3\n", r"missing column"),
        _table_case("duplicate tracer", _HEADER + _COLS + _ROW + _ROW, r"column tracer: tracer 1"),
    ]


def _experiment_case(cid: str, file: str, text: str, expect: str) -> Case:
    def make(tmp: Path):
        import numpy as np

        from silo_io.experiment_files import read_experiment, write_experiment
        from silo_io.residence_table import ResidenceTable, geometry_dict

        rows = [
            {"test": "a", "level": 1, "z_m": 0.05, "offset_m": 0.0, "tracer": 1, "residence_s": 2.5}
        ]
        table = ResidenceTable.from_rows(rows, geometry=geometry_dict("planar", width_m=0.4))
        d = write_experiment(
            tmp / "e", table, [{"t_s": 0.0, "x_m": np.array([0.1]), "z_m": np.array([0.2])}]
        )
        (d / file).write_text(text)
        return lambda: read_experiment(d)

    from silo_io.residence_table import TableError

    return Case(f"experiment:{cid}", make, expect, error=TableError)


def experiment_cases() -> list[Case]:
    S, D = "surface_profiles.csv", "discharge_record.csv"
    return [
        _experiment_case(
            "surface inf", S, "t_s,x_m,z_m\n0,0.1,inf\n", r"column z_m: expected a finite"
        ),
        _experiment_case(
            "surface x outside",
            S,
            "t_s,x_m,z_m\n0,0.7,0.1\n",
            r"column x_m: expected a value in \[0, 0.4\]",
        ),
        _experiment_case(
            "surface negative t",
            S,
            "t_s,x_m,z_m\n-1,0.1,0.1\n",
            r"column t_s: expected a value >= 0",
        ),
        _experiment_case(
            "surface header", S, "t,x,z\n0,0.1,0.1\n", r"expected the header row t_s,x_m,z_m"
        ),
        _experiment_case(
            "surface text", S, "t_s,x_m,z_m\n0,left,0.1\n", r"column x_m: expected a number"
        ),
        _experiment_case(
            "discharge decreasing",
            D,
            "t_s,volume_m3\n0,0.0\n1,0.02\n2,0.01\n",
            r"row 4, column volume_m3: expected a discharged volume that never decreases",
        ),
        _experiment_case(
            "discharge negative",
            D,
            "t_s,volume_m3\n0,-0.01\n",
            r"column volume_m3: expected a value >= 0",
        ),
        _experiment_case("discharge blank", D, "t_s,volume_m3\n0,\n", r"column volume_m3: empty"),
        _experiment_case(
            "discharge nan", D, "t_s,volume_m3\n0,nan\n", r"column volume_m3: expected a finite"
        ),
        _experiment_case(
            "discharge time back",
            D,
            "t_s,volume_m3\n1,0\n0.5,0.01\n",
            r"column t_s: expected times increasing",
        ),
    ]
