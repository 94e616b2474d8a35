"""The run summary's contract (silo_io.summary): what the simulator writes is what every reader
gets back, and a summary that breaks the contract is one line naming the key."""

import json
import math

import pytest

from silo_io.summary import SCHEMA_VERSION, RepeatsSummary, RunSummary, SummaryError
from tests.summaries import summary


def test_json_round_trip_keeps_every_field_and_nan(tmp_path):
    s = summary(wall_time_s=9.5, mcap="run.mcap")
    s.write(tmp_path / "summary.json")
    d = json.loads((tmp_path / "summary.json").read_text())
    assert d["schema_version"] == SCHEMA_VERSION and "figure" not in d  # unset: left out
    assert d["kinematic_B"]["B_m"] == [0.01, None]  # NaN is null in JSON
    back = RunSummary.read(tmp_path / "summary.json")
    assert math.isnan(back.kinematic_B.B_m[1])
    assert back.replace(kinematic_B=s.kinematic_B) == s


def test_a_summary_from_before_the_schema_version_reads_as_version_0():
    d = summary().to_dict()
    del d["schema_version"]
    assert RunSummary.from_dict(d).schema_version == 0


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda d: d.pop("fill_height_m"), "key 'fill_height_m' missing"),
        (lambda d: d.update(seed="1"), "key 'seed': expected an integer"),
        (lambda d: d.update(settled=1), "key 'settled': expected true or false"),
        (lambda d: d.update(fill_hieght_m=0.2), "unknown summary key 'fill_hieght_m'"),
        (lambda d: d.update(schema_version=SCHEMA_VERSION + 1), "a newer writer"),
        (lambda d: d["angle_of_repose"].pop("left_deg"), "'angle_of_repose': expected an object"),
        (lambda d: d["kinematic_B"].update(B_m="x"), "kinematic_B'.B_m: expected a list"),
    ],
)
def test_a_broken_summary_is_one_line_naming_the_key(change, words):
    d = summary().to_dict()
    change(d)
    with pytest.raises(SummaryError) as err:
        RunSummary.from_dict(d, "out/summary.json")
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("out/summary.json") and words in msg


def test_repeats_summary_means_over_repeats_and_reads_back(tmp_path):
    a = summary(seed=1, discharge_time_s=3.0, angle_of_repose_deg=math.nan)
    b = summary(seed=2, discharge_time_s=5.0, angle_of_repose_deg=30.0)
    RepeatsSummary("made-up", (a, b)).write(tmp_path / "summary.json")
    d = json.loads((tmp_path / "summary.json").read_text())
    assert d["seeds"] == [1, 2] and d["discharge_time_s"] == 4.0
    assert d["angle_of_repose_deg"] == 30.0  # the finite values only
    back = RepeatsSummary.read(tmp_path / "summary.json")
    assert back.seeds == (1, 2) and back.repeats[1] == b
    one = RepeatsSummary("made-up", (a,)).to_dict()
    assert one["particles_filled"] == 1000 and isinstance(one["particles_filled"], int)


def test_a_summary_file_that_is_not_json_names_the_file(tmp_path):
    for cls in (RunSummary, RepeatsSummary):
        (tmp_path / "summary.json").write_text('{"scenario": ')
        with pytest.raises(SummaryError, match=r"summary.json: expected a JSON summary"):
            cls.read(tmp_path / "summary.json")
