"""The MCAP log contract: topics, schemas and message encodings, for writer and reader alike.

One MCAP file per run (SPEC section 6). Message log times are simulated time since the
outlet opened, in nanoseconds. Positions are in the silo frame of ``SPEC.md`` section 2
(``x`` from the left wall, ``z`` up from the floor, metres). In the Foxglove messages the
silo's vertical ``z`` is the message frame's ``y`` axis, and the message pose turns that
frame by +90 degrees about ``x`` so that the silo stands upright in Foxglove's 3-D panel.

======================== ===================== =====================================================
topic                    schema                content
======================== ===================== =====================================================
``/silo/geometry``       json                  walls, floor, outlet, hopper segments; once
``/silo/scene``          foxglove.SceneUpdate  the same as lines, for display; once
``/tracers``             json                  template tracers: label, level, number, nominal and
                                               actual initial position, particle id; once
``/particles``           foxglove.PointCloud   per frame: x, y (= z), vx, vy (= vz), radius, id
``/exits``               json                  per frame: the exits since the last frame: ids,
                                               exit times, initial positions, tracer labels
``/truth/discharge``     json                  per frame: filled, discharged, remaining, area
``/truth/surface``       json                  per frame: top-surface profile z(x)
``/truth/fcb``           json                  per frame: FCB left/right x per row, 3 definitions
                                               and the threshold sweep (silo_io.fcb_definitions)
``/truth/dilation``      json                  per frame: packing fractions, dilation psi
``/truth/fields``        foxglove.Grid         per frame: coarse-grained vx, vz, packing fraction,
                                               displaced fraction, one cell per grid cell
``/truth/summary``       json                  once at the end: repose angle, B(z), dead zone, ...
======================== ===================== =====================================================

Metadata record ``scenario`` holds the resolved scenario (JSON), the seed and the software
versions; metadata ``run_summary`` the end-of-run summary; attachment ``scenario.toml`` the
scenario file as given.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap_protobuf.schema import build_file_descriptor_set

CONTRACT_VERSION = "1"

TOPIC_GEOMETRY = "/silo/geometry"
TOPIC_SCENE = "/silo/scene"
TOPIC_TRACERS = "/tracers"
TOPIC_PARTICLES = "/particles"
TOPIC_EXITS = "/exits"
TOPIC_DISCHARGE = "/truth/discharge"
TOPIC_SURFACE = "/truth/surface"
TOPIC_FCB = "/truth/fcb"
TOPIC_DILATION = "/truth/dilation"
TOPIC_FIELDS = "/truth/fields"
TOPIC_SUMMARY = "/truth/summary"

METADATA_SCENARIO = "scenario"
METADATA_SUMMARY = "run_summary"
ATTACHMENT_SCENARIO = "scenario.toml"

FRAME_ID = "silo"

#: FCB truth definitions (SPEC section 5), in the order they are logged.
FCB_DEFINITIONS = ("displacement", "relative_speed", "absolute_speed")

#: Point cloud fields: name -> numpy dtype; packed little-endian in this order.
POINT_FIELDS = (
    ("x", "<f4"),
    ("y", "<f4"),
    ("vx", "<f4"),
    ("vy", "<f4"),
    ("radius", "<f4"),
    ("id", "<u4"),
)
POINT_DTYPE = np.dtype([(n, t) for n, t in POINT_FIELDS])

#: Grid fields of /truth/fields, float32 each.
GRID_FIELDS = ("vx", "vz", "packing_fraction", "displaced_fraction")
GRID_DTYPE = np.dtype([(n, "<f4") for n in GRID_FIELDS])

_NUMERIC = {"<f4": PackedElementField.FLOAT32, "<u4": PackedElementField.UINT32}

#: JSON schemas of the json topics (draft 2020-12, kept loose: arrays of numbers or null).
_NUM_ARRAY = {"type": "array", "items": {"type": ["number", "null"]}}
JSON_SCHEMAS: dict[str, dict] = {
    TOPIC_GEOMETRY: {
        "type": "object",
        "title": "silo.Geometry",
        "properties": {
            "width_m": {"type": "number"},
            "height_m": {"type": "number"},
            "outlet_left_m": {"type": "number"},
            "outlet_right_m": {"type": "number"},
            "outlet_centre_m": {"type": "number"},
            "segments_m": {"type": "array", "items": {"type": "array"}},
        },
    },
    TOPIC_TRACERS: {
        "type": "object",
        "title": "silo.Tracers",
        "properties": {"tracers": {"type": "array", "items": {"type": "object"}}},
    },
    TOPIC_EXITS: {
        "type": "object",
        "title": "silo.Exits",
        "properties": {
            "t_s": _NUM_ARRAY,
            "id": _NUM_ARRAY,
            "x0_m": _NUM_ARRAY,
            "z0_m": _NUM_ARRAY,
            "tracer": {"type": "array", "items": {"type": "string"}},
        },
    },
    TOPIC_DISCHARGE: {
        "type": "object",
        "title": "silo.Discharge",
        "properties": {
            "t_s": {"type": "number"},
            "filled": {"type": "integer"},
            "discharged": {"type": "integer"},
            "remaining": {"type": "integer"},
            "discharged_area_m2": {"type": "number"},
            "kinetic_energy_j_per_m": {"type": "number"},
        },
    },
    TOPIC_SURFACE: {
        "type": "object",
        "title": "silo.Surface",
        "properties": {"t_s": {"type": "number"}, "x_m": _NUM_ARRAY, "z_m": _NUM_ARRAY},
    },
    TOPIC_FCB: {
        "type": "object",
        "title": "silo.FlowChannelBoundary",
        "properties": {
            "t_s": {"type": "number"},
            "z_m": _NUM_ARRAY,
            "definitions": {"type": "object"},
            "sweep": {"type": "object"},
        },
    },
    TOPIC_DILATION: {
        "type": "object",
        "title": "silo.Dilation",
        "properties": {
            "t_s": {"type": "number"},
            "packing_fraction_initial": {"type": ["number", "null"]},
            "packing_fraction_flowing": {"type": ["number", "null"]},
            "dilation": {"type": ["number", "null"]},
        },
    },
    TOPIC_SUMMARY: {"type": "object", "title": "silo.Summary"},
}

PROTOBUF_TOPICS = {TOPIC_PARTICLES: PointCloud, TOPIC_FIELDS: Grid, TOPIC_SCENE: SceneUpdate}


def protobuf_schema(cls) -> tuple[str, bytes]:
    """The MCAP schema of a protobuf message class.

    Parameters
    ----------
    cls : the message class (a Foxglove well-known schema)

    Returns
    -------
    name : str
    data : bytes
        the serialized FileDescriptorSet
    """
    return cls.DESCRIPTOR.full_name, build_file_descriptor_set(cls).SerializeToString()


def json_schema(topic: str) -> tuple[str, bytes]:
    """The MCAP schema of a JSON topic.

    Parameters
    ----------
    topic : a topic of :data:`JSON_SCHEMAS`

    Returns
    -------
    name : str
    data : bytes
        the JSON Schema, encoded
    """
    schema = JSON_SCHEMAS[topic]
    return schema["title"], json.dumps(schema).encode()


# --------------------------------------------------------------------------- json helpers


def jsonable(value: Any) -> Any:
    """A value made JSON-able: NaN and inf become null (JSON has neither); numpy values become
    Python ones; a dataclass result becomes the mapping of its fields (one level at a time).

    Parameters
    ----------
    value : any value

    Returns
    -------
    object
        dicts, lists, str, int, float, bool or None
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return jsonable({f.name: getattr(value, f.name) for f in dataclasses.fields(value)})
    if isinstance(value, dict):
        return {str(k) if isinstance(k, np.str_) else k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "iub":
            return value.tolist()
        a = np.asarray(value, dtype=float)
        lst = a.tolist()
        if np.isfinite(a).all():
            return lst
        return jsonable(lst)
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.str_):
        return str(value)
    return value


def encode_json(payload: dict) -> bytes:
    """A JSON message's payload (:func:`jsonable`, compact).

    Parameters
    ----------
    payload : the message

    Returns
    -------
    bytes
    """
    return json.dumps(jsonable(payload), separators=(",", ":")).encode()


def decode_json(data: bytes) -> dict[str, Any]:
    """A JSON message's payload.

    Parameters
    ----------
    data : the message's bytes

    Returns
    -------
    dict
    """
    return json.loads(data)


def nan_array(values: list) -> np.ndarray:
    """A JSON array with nulls back to a float array with NaN.

    Parameters
    ----------
    values : the array as JSON gave it

    Returns
    -------
    numpy.ndarray
    """
    return np.array([np.nan if v is None else v for v in values], dtype=float)


# --------------------------------------------------------------------------- foxglove helpers

_UPRIGHT = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))  # x, y, z, w: +90 deg about x


def _set_pose(msg) -> None:
    msg.pose.position.x = msg.pose.position.y = msg.pose.position.z = 0.0
    q = msg.pose.orientation
    q.x, q.y, q.z, q.w = _UPRIGHT


def _set_time(msg, t_s: float) -> None:
    ns = int(round(t_s * 1e9))
    msg.timestamp.seconds, msg.timestamp.nanos = divmod(ns, 1_000_000_000)


def encode_particles(t_s: float, x_m, z_m, vx_m_s, vz_m_s, radius_m, ids) -> bytes:
    """A foxglove.PointCloud of every particle in the silo at one time.

    Parameters
    ----------
    t_s : the time since opening [s]
    x_m, z_m : positions [m]
    vx_m_s, vz_m_s : velocities [m/s]
    radius_m : radii [m]
    ids : particle ids

    Returns
    -------
    bytes
    """
    rec = np.empty(len(x_m), dtype=POINT_DTYPE)
    rec["x"], rec["y"], rec["vx"], rec["vy"] = x_m, z_m, vx_m_s, vz_m_s
    rec["radius"], rec["id"] = radius_m, ids
    msg = PointCloud(frame_id=FRAME_ID, point_stride=POINT_DTYPE.itemsize, data=rec.tobytes())
    _set_time(msg, t_s)
    _set_pose(msg)
    for name, dt in POINT_FIELDS:
        msg.fields.add(name=name, offset=POINT_DTYPE.fields[name][1], type=_NUMERIC[dt])
    return msg.SerializeToString()


def decode_particles(data: bytes) -> dict[str, np.ndarray]:
    """The arrays of a /particles message.

    Parameters
    ----------
    data : the message's bytes

    Returns
    -------
    dict of str to numpy.ndarray
        ``x_m``, ``z_m`` [m], ``vx_m_s``, ``vz_m_s`` [m/s], ``radius_m`` [m], ``id``
    """
    msg = PointCloud.FromString(data)
    names = [f.name for f in msg.fields]
    if names != [n for n, _ in POINT_FIELDS] or msg.point_stride != POINT_DTYPE.itemsize:
        raise ValueError(f"/particles: fields {names} do not match contract {CONTRACT_VERSION}")
    rec = np.frombuffer(msg.data, dtype=POINT_DTYPE)
    return {
        "x_m": rec["x"].astype(float),
        "z_m": rec["y"].astype(float),
        "vx_m_s": rec["vx"].astype(float),
        "vz_m_s": rec["vy"].astype(float),
        "radius_m": rec["radius"].astype(float),
        "id": rec["id"].astype(np.int64),
        "t_s": msg.timestamp.seconds + msg.timestamp.nanos * 1e-9,
    }


def encode_fields(
    t_s: float, x0_m: float, z0_m: float, cell_m: float, fields: dict[str, np.ndarray]
) -> bytes:
    """A foxglove.Grid of coarse-grained fields.

    Parameters
    ----------
    t_s : the time since opening [s]
    x0_m, z0_m : the grid's lower-left corner [m]
    cell_m : the cell size [m]
    fields : :data:`GRID_FIELDS` -> (n_rows, n_cols) arrays, row 0 lowest, in their units

    Returns
    -------
    bytes
    """
    shape = fields[GRID_FIELDS[0]].shape
    rec = np.empty(shape, dtype=GRID_DTYPE)
    for n in GRID_FIELDS:
        rec[n] = np.nan_to_num(fields[n], nan=0.0)
    msg = Grid(
        frame_id=FRAME_ID,
        column_count=shape[1],
        cell_stride=GRID_DTYPE.itemsize,
        row_stride=GRID_DTYPE.itemsize * shape[1],
        data=rec.tobytes(),
    )
    msg.cell_size.x = msg.cell_size.y = cell_m
    _set_time(msg, t_s)
    _set_pose(msg)
    msg.pose.position.x, msg.pose.position.z = x0_m, z0_m
    for n in GRID_FIELDS:
        msg.fields.add(name=n, offset=GRID_DTYPE.fields[n][1], type=PackedElementField.FLOAT32)
    return msg.SerializeToString()


def decode_fields(data: bytes) -> dict[str, Any]:
    """The fields of a /truth/fields message.

    Parameters
    ----------
    data : the message's bytes

    Returns
    -------
    dict
        each of :data:`GRID_FIELDS` -> (n_rows, n_cols) array; ``t_s`` [s], ``cell_m``,
        ``x0_m``, ``z0_m`` [m]

    Raises
    ------
    ValueError
        when the fields are not the contract's
    """
    msg = Grid.FromString(data)
    names = [f.name for f in msg.fields]
    if names != list(GRID_FIELDS):
        raise ValueError(f"/truth/fields: fields {names} do not match contract {CONTRACT_VERSION}")
    rec = np.frombuffer(msg.data, dtype=GRID_DTYPE).reshape(-1, msg.column_count)
    out = {n: rec[n].astype(float) for n in GRID_FIELDS}
    out.update(
        t_s=msg.timestamp.seconds + msg.timestamp.nanos * 1e-9,
        cell_m=msg.cell_size.x,
        x0_m=msg.pose.position.x,
        z0_m=msg.pose.position.z,
    )
    return out


def encode_scene(segments_m: list) -> bytes:
    """The silo outline as a foxglove.SceneUpdate of line segments (display only).

    Parameters
    ----------
    segments_m : the wall segments ``((x0, z0), (x1, z1))`` [m]

    Returns
    -------
    bytes
    """
    msg = SceneUpdate()
    ent = msg.entities.add(frame_id=FRAME_ID, id="silo")
    line = ent.lines.add(type=2, thickness=0.004)  # LINE_LIST
    _set_pose(line)
    line.color.r, line.color.g, line.color.b, line.color.a = 0.2, 0.2, 0.2, 1.0
    for (x0, z0), (x1, z1) in segments_m:
        line.points.add(x=x0, y=z0, z=0.0)
        line.points.add(x=x1, y=z1, z=0.0)
    return msg.SerializeToString()
