"""The bad-input corpus (issue 12 item 8): every case a user could hand the project, with the
one-line message it must get.

Each :class:`Case` builds its input in a temporary folder and either runs the ``silo``
command in-process (``argv``) or calls an API reader (``call``). :func:`classify` runs one
case and says what happened:

``clear``      a non-zero exit (or the expected exception) with one line matching ``expect``
``traceback``  an unexpected exception, or a traceback on stderr
``silent``     exit status 0 / no exception: the bad input was accepted
``unclear``    the right kind of failure with a message that is not one line or does not match
``hang``       still running after :data:`HANG_S` seconds

``tests/unit/test_bad_input_corpus.py`` asserts ``clear`` for every case;
``python -m tests.bad_inputs`` prints the tally (the issue's figures).
"""

from __future__ import annotations

import contextlib
import io
import math
import re
import signal
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import tomli_w

HANG_S = 30


@dataclass(frozen=True)
class Case:
    id: str
    make: Callable[[Path], list[str] | Callable[[], object]]  #: argv, or a call to make
    expect: str  #: regex the one-line message must match (re.search)
    status: int = 2  #: the exit status expected of a command
    error: type | tuple = field(default=Exception)  #: the exception expected of a call


# ---------------------------------------------------------------- scenarios (silo run FILE)


def _tiny() -> dict:
    from silo_io.scenario_toml import builtin_text

    return tomllib.loads(builtin_text("tiny"))


def _scenario_case(
    cid: str,
    edit: Callable[[dict], None] | None,
    expect: str,
    text: str | bytes | None = None,
    status: int = 2,
) -> Case:
    def make(tmp: Path):
        f = tmp / "s.toml"
        if text is not None:
            (f.write_bytes if isinstance(text, bytes) else f.write_text)(text)
        else:
            doc = _tiny()
            edit(doc)
            f.write_text(tomli_w.dumps(doc))
        return ["run", str(f), "--out", str(tmp / "out"), "--quiet"]

    return Case(f"scenario:{cid}", make, expect, status)


def _set(section: str, key: str, value):
    def edit(doc):
        doc.setdefault(section, {})[key] = value

    return edit


def _drop(section: str, key: str | None = None):
    def edit(doc):
        if key is None:
            del doc[section]
        else:
            del doc[section][key]

    return edit


FLOAT_KEYS = {
    "geometry": ["width_m", "height_m", "outlet_width_m", "wall_thickness_m"],
    "material": [
        "diameter_m",
        "polydispersity",
        "density_kg_m3",
        "friction",
        "wall_friction",
        "restitution",
        "rolling_resistance",
        "front_back_friction",
        "front_back_janssen_length_m",
        "angular_damping_per_s",
        "angle_of_repose_target_deg",
    ],
    "filling": [
        "fill_height_m",
        "settle_speed_m_per_s",
        "settle_time_limit_s",
        "pour_rate_particles_per_s",
    ],
    "discharge": ["stop_after_no_exit_s", "time_limit_s"],
    "logging": ["frame_rate_hz", "field_cell_m"],
    "numerics": ["time_step_s", "collision_slop_m"],
}
INT_KEYS = {"material": ["polygon_sides"], "numerics": ["solver_iterations", "seed"]}
CHOICE_KEYS = {
    ("material", "shape"): "sphere",
    ("filling", "method"): "poured",
    ("geometry", "outlet_position"): "left",
    ("tracers", "template"): "random",
}


def scenario_cases() -> list[Case]:
    cases = []
    for sec, keys in FLOAT_KEYS.items():
        for k in keys:
            where = rf"\[{sec}\]\.{k}: expected"
            cases += [
                _scenario_case(f"{sec}.{k}=string", _set(sec, k, "ten"), where),
                _scenario_case(f"{sec}.{k}=-1", _set(sec, k, -1.0), where),
                _scenario_case(f"{sec}.{k}=nan", _set(sec, k, math.nan), where),
                _scenario_case(f"{sec}.{k}=inf", _set(sec, k, math.inf), where),
            ]
    for sec, keys in INT_KEYS.items():
        for k in keys:
            where = rf"\[{sec}\]\.{k}: expected"
            cases += [
                _scenario_case(f"{sec}.{k}=string", _set(sec, k, "six"), where),
                _scenario_case(f"{sec}.{k}=2.5", _set(sec, k, 2.5), where),
                _scenario_case(f"{sec}.{k}=-3", _set(sec, k, -3), where),
            ]
    for (sec, k), bad in CHOICE_KEYS.items():
        cases.append(
            _scenario_case(
                f"{sec}.{k}={bad}", _set(sec, k, bad), rf"\[{sec}\]\.{k}: expected one of"
            )
        )
    for sec in (
        "scenario",
        "geometry",
        "material",
        "filling",
        "discharge",
        "logging",
        "numerics",
        "tracers",
    ):
        cases.append(
            _scenario_case(
                f"{sec}.unknown", _set(sec, "colour", "blue"), rf"\[{sec}\]\.colour: unknown key"
            )
        )
    for sec, k, hint in (("logging", "particles", "expected"), ("logging", "fields", "expected")):
        cases.append(
            _scenario_case(f"{sec}.{k}=yes", _set(sec, k, "yes"), rf"\[{sec}\]\.{k}: {hint}")
        )
    for sec, k in (
        ("scenario", "name"),
        ("geometry", "width_m"),
        ("material", "diameter_m"),
        ("material", "density_kg_m3"),
        ("material", "angle_of_repose_target_deg"),
    ):
        cases.append(
            _scenario_case(f"missing {sec}.{k}", _drop(sec, k), rf"\[{sec}\]\.{k}: missing")
        )
    for sec in ("scenario", "geometry", "material", "filling"):
        cases.append(_scenario_case(f"missing [{sec}]", _drop(sec), rf"{sec}: missing table"))
    cases += [
        _scenario_case("unknown section", _set("physics", "g", 9.81), r"physics: unknown"),
        _scenario_case(
            "section is a value",
            lambda d: d.__setitem__("geometry", 3),
            r"\[geometry\]: expected a table",
        ),
        _scenario_case(
            "invalid TOML", None, r"s\.toml: not valid TOML \(Expected", text="[scenario\nname=1"
        ),
        _scenario_case("empty file", None, r"scenario: missing table", text=""),
        _scenario_case("binary file", None, r"not a UTF-8 text file", text=b"\x00\xff\xfe\x01"),
        _scenario_case(
            "name empty",
            _set("scenario", "name", " / "),
            r"\[scenario\]\.name: expected a name with letters",
        ),
        _scenario_case(
            "name newline", _set("scenario", "name", "a\nb"), r"\[scenario\]\.name: expected"
        ),
        _scenario_case(
            "width in mm",
            lambda d: (d["geometry"].pop("width_m"), d["geometry"].__setitem__("width_mm", 400.0)),
            r"\[geometry\]\.width_mm: wrong unit; expected width_m",
        ),
        _scenario_case(
            "outlet wider than silo",
            _set("geometry", "outlet_width_m", 0.5),
            r"\[geometry\]\.outlet_width_m: expected",
        ),
        _scenario_case(
            "fill above silo",
            _set("filling", "fill_height_m", 0.5),
            r"\[filling\]\.fill_height_m: expected",
        ),
        _scenario_case(
            "two sides",
            lambda d: d["material"].update(shape="polygon", polygon_sides=2),
            r"\[material\]\.polygon_sides: expected an integer in \[3, 12\]",
        ),
        _scenario_case(
            "frame rate above step rate",
            _set("logging", "frame_rate_hz", 5000.0),
            r"\[logging\]\.frame_rate_hz: expected",
        ),
        _scenario_case(
            "discharge shorter than two frames",
            _set("discharge", "time_limit_s", 0.05),
            r"\[discharge\]\.time_limit_s: expected room for at least two frames",
        ),
        _scenario_case(
            "time step 1e-6",
            _set("numerics", "time_step_s", 1e-6),
            r"refused: \[numerics\]\.time_step_s = 1e-06 s is below",
        ),
        _scenario_case(
            "time step too long",
            _set("numerics", "time_step_s", 0.02),
            r"\[numerics\]\.time_step_s: expected",
        ),
        _scenario_case(
            "too few particles",
            _set("filling", "fill_height_m", 0.005),
            r"\[filling\]\.fill_height_m: expected a fill of at least 50 particles",
        ),
        _scenario_case(
            "height and count",
            _set("filling", "particle_count", 500),
            r"\[filling\]\.fill_height_m: expected exactly one",
        ),
        _scenario_case(
            "absurd workload",
            lambda d: (
                d["numerics"].update(time_step_s=1e-5) or d["discharge"].update(time_limit_s=1e4)
            ),
            r"refused: .* particle-steps is \d+ times the default",
        ),
        _scenario_case(
            "outlet centre outside",
            lambda d: d["geometry"].update(outlet_position="custom", outlet_centre_m=0.9),
            r"\[geometry\]\.outlet_centre_m: expected",
        ),
    ]
    return cases


# ---------------------------------------------------------------- calibrations


def _calibration_case(cid: str, edit, expect: str, text: str | bytes | None = None) -> Case:
    def make(tmp: Path):
        f = tmp / "c.toml"
        if text is not None:
            (f.write_bytes if isinstance(text, bytes) else f.write_text)(text)
        else:
            doc = tomllib.loads(
                (Path(__file__).parent / "data" / "calibration-tiny.toml").read_text()
            )
            edit(doc)
            f.write_text(tomli_w.dumps(doc))
        return ["calibrate", str(f), "--out", str(tmp / "cal"), "--quiet", "--cached-only"]

    return Case(f"calibration:{cid}", make, expect)


def calibration_cases() -> list[Case]:
    p = "parameters"
    return [
        _calibration_case(
            "no base",
            _drop("calibration", "base_scenario"),
            r"\[calibration\]\.base_scenario: missing",
        ),
        _calibration_case(
            "unknown base",
            _set("calibration", "base_scenario", "nosuch"),
            r"\[calibration\]\.base_scenario: nosuch: no such scenario",
        ),
        _calibration_case(
            "bad sampler",
            _set("calibration", "sampler", "annealing"),
            r"\[calibration\]\.sampler: expected one of",
        ),
        _calibration_case(
            "low above high",
            lambda d: d[p]["material.friction"].update(low=0.9),
            r"material\.friction.*low",
        ),
        _calibration_case(
            "empty choices",
            lambda d: d[p].__setitem__("material.shape", {"choices": []}),
            r"material\.shape.*choices",
        ),
        _calibration_case(
            "unknown key",
            lambda d: d[p].__setitem__("material.colour", {"low": 0.1, "high": 0.2}),
            r"material\.colour",
        ),
        _calibration_case(
            "bad section",
            lambda d: d[p].__setitem__("physics.g", {"low": 1, "high": 2}),
            r"physics\.g",
        ),
        _calibration_case(
            "zero trials", _set("proxy", "trials", 0), r"\[proxy\]\.trials: expected"
        ),
        _calibration_case("no seeds", _set("full", "seeds", []), r"\[full\]\.seeds: expected"),
        _calibration_case(
            "unknown target",
            lambda d: d["targets"].__setitem__("colour", {"tolerance": 1}),
            r"targets.*colour",
        ),
        _calibration_case(
            "negative tolerance",
            lambda d: d["targets"]["repose_deg"].update(tolerance=-2.0),
            r"repose_deg\]\.tolerance: expected",
        ),
        _calibration_case(
            "negative weight",
            lambda d: d["targets"]["repose_deg"].update(weight=-1.0),
            r"repose_deg\]\.weight: expected",
        ),
        _calibration_case(
            "bad override",
            lambda d: d["proxy"]["overrides"].update({"filling.fill_height_m": -1.0}),
            r"fill_height_m",
        ),
        _calibration_case(
            "invalid TOML", None, r"c\.toml: not valid TOML \(Expected", text="[calibration\n"
        ),
        _calibration_case("binary", None, r"cannot read calibration file", text=b"\xff\xfe\x00"),
        _calibration_case(
            "heights not numbers",
            _set("proxy", "heights_m", ["low"]),
            r"\[proxy\]\.heights_m: expected",
        ),
    ]


# ---------------------------------------------------------------- command lines


def _argv(cid: str, argv: list[str], expect: str, status: int = 2) -> Case:
    def make(tmp: Path):
        return [a.replace("{tmp}", str(tmp)) for a in argv]

    return Case(f"cli:{cid}", make, expect, status)


def cli_cases() -> list[Case]:
    return [
        _argv(
            "repeats 0",
            ["run", "tiny", "--repeats", "0", "--out", "{tmp}/o"],
            r"--repeats: expected",
        ),
        _argv(
            "repeats x",
            ["run", "tiny", "--repeats", "x", "--out", "{tmp}/o"],
            r"--repeats: expected a whole number",
        ),
        _argv("seed -1", ["run", "tiny", "--seed", "-1", "--out", "{tmp}/o"], r"--seed: expected"),
        _argv("unknown scenario", ["run", "nosuch", "--out", "{tmp}/o"], r"nosuch"),
        _argv("missing file", ["run", "{tmp}/none.toml", "--out", "{tmp}/o"], r"none\.toml"),
        _argv(
            "lost 1.5",
            ["validate", "tiny", "--lost", "1.5", "--out", "{tmp}/o"],
            r"--lost: expected",
        ),
        _argv(
            "timing sd -1",
            ["validate", "tiny", "--timing-sd", "-1", "--out", "{tmp}/o"],
            r"--timing-sd: expected",
        ),
        _argv(
            "validate repeats 0",
            ["validate", "tiny", "--repeats", "0", "--out", "{tmp}/o"],
            r"--repeats: expected",
        ),
        _argv("unknown command", ["simulate"], r"invalid choice: 'simulate'"),
        _argv("no command", [], r"required: COMMAND"),
        _argv("unknown option", ["run", "--colour", "blue"], r"unrecognized arguments: --colour"),
        _argv("calibrate no file", ["calibrate"], r"required: calibration"),
        _argv("calibrate missing file", ["calibrate", "{tmp}/none.toml"], r"none\.toml"),
        _argv(
            "regime missing log",
            ["regime", "{tmp}/none.mcap", "--out", "{tmp}/o"],
            r"none\.mcap: no such run log",
        ),
        _argv("inspect folder", ["inspect", "{tmp}"], r"no such run log"),
        _argv(
            "out is a file", ["run", "tiny", "--out", __file__, "--quiet"], r"--out .*: is a file"
        ),
        _argv(
            "unwritable out",
            ["run", "tiny", "--out", "/proc/silo-no/o", "--quiet"],
            r"cannot create folder",
        ),
        _argv(
            "regime out unwritable",
            ["regime", __file__, "--out", "/proc/silo-no/o"],
            r"not an MCAP run log",
        ),
        _argv(
            "coverage missing folder",
            ["coverage", "{tmp}/none", "--docs", "{tmp}/v.md"],
            r"none: no such directory; expected a validation output directory",
        ),
        _argv(
            "coverage no scorecards",
            ["coverage", "{tmp}", "--docs", "{tmp}/v.md"],
            r"no scorecard\.json under .*; expected validation output",
        ),
        _argv(
            "validate one scenario, docs missing",
            ["validate", "tiny", "--out", "{tmp}/o", "--docs", "{tmp}/none.md", "--quiet"],
            r"--docs .*none\.md: no combined scorecard there to update",
        ),
        _argv(
            "validate check without docs",
            ["validate", "tiny", "--out", "{tmp}/o", "--check", "--quiet"],
            r"--check: expected one scenario and --docs FILE",
        ),
        Case(
            "cli:coverage cut-short scorecard",
            _cut_scorecard,
            r"scorecard\.json: expected a scorecard",
        ),
    ]


def _cut_scorecard(tmp: Path) -> list[str]:
    """A validation folder whose scorecard.json was cut short (a crash mid-write)."""
    (tmp / "v" / "tiny").mkdir(parents=True)
    (tmp / "v" / "tiny" / "scorecard.json").write_text('{"scenario": "tiny", "aggre')
    return ["coverage", str(tmp / "v"), "--docs", str(tmp / "v.md")]


# ---------------------------------------------------------------- run logs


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


# ---------------------------------------------------------------- tables and experiment files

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


# ---------------------------------------------------------------- degenerate tables in analysis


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


def all_cases() -> list[Case]:
    return (
        scenario_cases()
        + calibration_cases()
        + cli_cases()
        + log_cases()
        + table_cases()
        + experiment_cases()
        + analysis_cases()
    )


# ---------------------------------------------------------------- running a case


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang


def classify(case: Case, tmp: Path) -> tuple[str, str]:
    """(outcome, message) of one case (module docstring)."""
    from silo.cli import main

    err = io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_S)
    try:
        made = case.make(tmp)
        if callable(made):
            try:
                made()
            except case.error as exc:
                return _judge(str(exc), case.expect, "")
            return "silent", "no exception"
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()) as out:
            try:
                status = main(made)
            except SystemExit as exc:  # argparse
                status = exc.code
        if status == 0:
            return "silent", "exit status 0"
        text = err.getvalue().strip() or out.getvalue().strip()
        if status != case.status:
            return "unclear", f"exit status {status}: {text}"
        return _judge(text, case.expect, text)
    except _Hang:
        return "hang", f"still running after {HANG_S} s"
    except Exception as exc:  # noqa: BLE001 - the point is to catch what escapes
        return "traceback", f"{type(exc).__name__}: {exc}"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _judge(message: str, expect: str, stderr: str) -> tuple[str, str]:
    if "Traceback" in stderr:
        return "traceback", stderr.splitlines()[-1]
    if "\n" in message.strip() or not re.search(expect, message):
        return "unclear", message
    return "clear", message


def tally() -> dict[str, int]:
    """Run the whole corpus; counts per outcome, printed with every case that is not clear."""
    import tempfile

    counts: dict[str, int] = {}
    for case in all_cases():
        with tempfile.TemporaryDirectory() as tmp:
            outcome, msg = classify(case, Path(tmp))
        counts[outcome] = counts.get(outcome, 0) + 1
        if outcome != "clear":
            print(f"{outcome:9s} {case.id}: {msg}")
    return counts


if __name__ == "__main__":
    c = tally()
    print(f"{sum(c.values())} bad inputs: " + ", ".join(f"{k} {v}" for k, v in sorted(c.items())))
