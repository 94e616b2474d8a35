"""Write-then-read harness for the MCAP contract (no simulator involved)."""

import json

import numpy as np
import pytest

from silo_io import mcap_contract as C
from silo_io.run_log import RunLogWriter, read_run
from tests.summaries import summary


def _write(path, frames=3, close=True):
    rng = np.random.default_rng(0)
    w = RunLogWriter(path)
    w.metadata(
        C.METADATA_SCENARIO,
        {"scenario_json": json.dumps({"name": "x"}), "seed": "7", "versions": "{}"},
    )
    w.attachment(C.ATTACHMENT_SCENARIO, "application/toml", b"[scenario]\nname='x'\n")
    w.write_json(C.TOPIC_GEOMETRY, 0.0, {"width_m": 0.3, "segments_m": [[[0, 0], [0, 1]]]})
    w.write(C.TOPIC_SCENE, 0.0, C.encode_scene([((0, 0), (0, 1))]))
    w.write_json(C.TOPIC_TRACERS, 0.0, {"tracers": [{"label": "L1T01", "id": 3}]})
    sent = []
    for k in range(frames):
        t = 0.1 * k
        n = 50 - k
        x, z = rng.random(n), rng.random(n)
        sent.append((x, z))
        w.write(
            C.TOPIC_PARTICLES,
            t,
            C.encode_particles(t, x, z, -x, -z, np.full(n, 0.005), np.arange(n)),
        )
        grid = {name: rng.random((4, 5)) for name in C.GRID_FIELDS}
        w.write(C.TOPIC_FIELDS, t, C.encode_fields(t, 0.0, 0.0, 0.02, grid))
        w.write_json(
            C.TOPIC_EXITS,
            t,
            {"t_s": [t], "id": [49 - k], "x0_m": [0.1], "z0_m": [np.nan], "tracer": [""]},
        )
        w.write_json(
            C.TOPIC_DISCHARGE, t, {"t_s": t, "filled": 50, "discharged": k, "remaining": n}
        )
        w.flush()
    if close:
        w.write_json(C.TOPIC_SUMMARY, 0.3, summary(seed=7).to_dict())
        w.close()
    return w, sent


def test_round_trip(tmp_path):
    _write(tmp_path / "a.mcap")
    log = read_run(tmp_path / "a.mcap")
    assert log.complete and log.seed == 7 and log.scenario == {"name": "x"}
    assert log.scenario_toml.startswith("[scenario]")
    assert log.geometry["width_m"] == 0.3 and log.tracers[0]["label"] == "L1T01"
    assert len(log.particles) == 3 and len(log.fields) == 3
    np.testing.assert_allclose(log.frame_t_s, [0.0, 0.1, 0.2])
    p = log.particles[1]
    assert len(p["x_m"]) == 49 and p["id"][-1] == 48
    np.testing.assert_allclose(p["vx_m_s"], -p["x_m"], rtol=1e-6)  # float32 packing
    assert log.fields[0]["packing_fraction"].shape == (4, 5)
    np.testing.assert_array_equal(log.exits["id"], [49, 48, 47])
    assert np.isnan(log.exits["z0_m"][0])  # NaN -> null -> NaN
    assert log.summary.to_dict() == summary(seed=7).to_dict()


def test_truncated_file_keeps_flushed_frames(tmp_path):
    """A file cut anywhere after frame k's flush still yields frames 0..k (a killed run)."""
    path = tmp_path / "b.mcap"
    w, _ = _write(path, frames=4, close=False)
    w._file.flush()
    data = path.read_bytes()
    for cut in (len(data), len(data) - 7, len(data) // 2):
        (tmp_path / "c.mcap").write_bytes(data[:cut])
        log = read_run(tmp_path / "c.mcap")
        assert not log.complete
        assert log.seed == 7
        n = len(log.particles)
        assert n >= (4 if cut == len(data) else 1)
        # exits and discharge records are never ahead of, or behind, the frames read
        assert len(log.exits["id"]) in (n - 1, n, n + 1)


def test_contract_field_mismatch_raises():
    from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud

    msg = PointCloud(point_stride=4)
    msg.fields.add(name="x", offset=0, type=7)
    with pytest.raises(ValueError, match="do not match contract"):
        C.decode_particles(msg.SerializeToString())


def test_a_log_whose_summary_breaks_the_contract_names_the_file_and_key(tmp_path):
    """The summary topic is read through silo_io.summary: a missing key is one line naming
    the log and the key, not a log read as if it were whole."""
    from silo_io.run_log import RunLogError

    path = tmp_path / "s.mcap"
    bad = summary().to_dict()
    del bad["particles_filled"]
    with RunLogWriter(path) as w:
        w.write_json(C.TOPIC_SUMMARY, 0.3, bad)
    with pytest.raises(RunLogError) as err:
        read_run(path)
    msg = str(err.value)
    assert str(path) in msg and "'particles_filled' missing" in msg and "\n" not in msg
