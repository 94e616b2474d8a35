"""Writing and reading one run's MCAP log (the contract is :mod:`silo_io.mcap_contract`).

The writer flushes a chunk at every frame, so a run that is killed leaves a file whose
frames and exits up to the last frame can all be read back: :func:`read_run` reads a file
without a footer record by record and stops at the first incomplete one (``complete`` is
then ``False``). Reading needs neither pymunk nor the simulator.

Integrity. Every chunk carries the CRC of its uncompressed data and the data section a CRC
of all its bytes (written at close); the reader checks both and the magic bytes, and tells
three cases apart (``RunLog.integrity``):

``complete``
    footer reached, every CRC good;
``truncated``
    the file ends inside the data section and does not end with the closing magic (a killed
    run): everything up to the last good record is returned, ``complete`` is ``False`` and
    ``reached_t_s`` says how far it goes;
corrupted, or not an MCAP at all
    :class:`RunLogError`, one line naming the file and the byte offset. A file that ends with
    the closing magic was closed by its writer, so a record it cannot read is damage, never
    truncation.
"""

from __future__ import annotations

import functools
import json
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Footer, Message, Metadata
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from . import mcap_contract as C
from .scenario import Scenario
from .summary import RunSummary, SummaryError


class RunLogWriter:
    """Writes the topics of the contract; one instance per run file.

    Use as a context manager; :meth:`close` writes the summary section and footer.
    """

    def __init__(self, path: str | Path, *, chunk_size: int = 4 * 1024 * 1024):
        self.path = Path(path)
        self._file = open(self.path, "wb")  # noqa: SIM115 - closed by close() / __exit__
        self._writer = Writer(
            self._file,
            chunk_size=chunk_size,
            compression=CompressionType.ZSTD,
            enable_data_crcs=True,
        )
        self._writer.start(profile="", library=f"silo-testbed contract {C.CONTRACT_VERSION}")
        self._channels: dict[str, int] = {}
        self._seq = 0
        self.closed = False

    def _channel(self, topic: str) -> int:
        if topic not in self._channels:
            if topic in C.PROTOBUF_TOPICS:
                name, data = C.protobuf_schema(C.PROTOBUF_TOPICS[topic])
                sid = self._writer.register_schema(name, "protobuf", data)
                self._channels[topic] = self._writer.register_channel(topic, "protobuf", sid)
            else:
                name, data = C.json_schema(topic)
                sid = self._writer.register_schema(name, "jsonschema", data)
                self._channels[topic] = self._writer.register_channel(topic, "json", sid)
        return self._channels[topic]

    def write(self, topic: str, t_s: float, data: bytes) -> None:
        """Write one message (its channel registered on first use).

        Parameters
        ----------
        topic : the topic (:mod:`silo_io.mcap_contract`)
        t_s : the simulated time [s], the message's log time
        data : the encoded message
        """
        ns = int(round(max(t_s, 0.0) * 1e9))
        self._seq += 1
        self._writer.add_message(
            self._channel(topic), log_time=ns, data=data, publish_time=ns, sequence=self._seq
        )

    def write_json(self, topic: str, t_s: float, payload: dict) -> None:
        """Write one JSON message.

        Parameters
        ----------
        topic : a JSON topic
        t_s : the simulated time [s]
        payload : the message (:func:`~silo_io.mcap_contract.jsonable`)
        """
        self.write(topic, t_s, C.encode_json(payload))

    def metadata(self, name: str, values: dict[str, str]) -> None:
        """A metadata record, flushed at once.

        Parameters
        ----------
        name : the record's name
        values : key -> value (stored as strings)
        """
        self._writer.add_metadata(name, {k: str(v) for k, v in values.items()})
        self._writer.flush()

    def attachment(self, name: str, media_type: str, data: bytes) -> None:
        """An attachment, flushed at once (the scenario's text, say).

        Parameters
        ----------
        name : its name
        media_type : its MIME type
        data : its bytes
        """
        self._writer.add_attachment(0, 0, name, media_type, data)
        self._writer.flush()

    def flush(self) -> None:
        """End the chunk in progress and push it to disk (called once per frame)."""
        self._writer.flush()

    def close(self) -> None:
        if not self.closed:
            self._writer.finish()
            self._file.close()
            self.closed = True

    def __enter__(self) -> RunLogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class RunLog:
    """Everything one run's MCAP holds, decoded to numpy.

    Attributes
    ----------
    scenario : dict, the resolved scenario as stored (JSON); :attr:`resolved_scenario` is it
        as a :class:`silo_io.scenario.Scenario`; ``seed``, ``versions`` from the same metadata
    scenario_toml : str, the scenario file as given (attachment)
    geometry : dict, ``/silo/geometry``
    tracers : list of dict, ``/tracers``
    exits : dict of arrays ``t_s, id, x0_m, z0_m`` and a list ``tracer`` (label or "")
    frame_t_s : (n_frames,) times of the ``/particles`` frames [s]
    particles : list of dicts of arrays, see :func:`silo_io.mcap_contract.decode_particles`
    discharge, surface, fcb, dilation : lists of per-frame dicts
    fields : list of dicts of 2-D arrays (:func:`silo_io.mcap_contract.decode_fields`)
    summary : :class:`silo_io.summary.RunSummary` or None (None when the run did not finish)
    complete : bool, False when the file ends without a footer (a killed run)
    """

    scenario: dict = field(default_factory=dict)
    seed: int | None = None
    versions: dict = field(default_factory=dict)
    scenario_toml: str = ""
    geometry: dict = field(default_factory=dict)
    tracers: list = field(default_factory=list)
    exits: dict = field(default_factory=dict)
    particles: list = field(default_factory=list)
    discharge: list = field(default_factory=list)
    surface: list = field(default_factory=list)
    fcb: list = field(default_factory=list)
    dilation: list = field(default_factory=list)
    fields: list = field(default_factory=list)
    summary: RunSummary | None = None
    complete: bool = False
    integrity: str = "truncated"  #: "complete" or "truncated" (module docstring)
    reached_t_s: float = 0.0  #: latest message time read [s]
    messages: dict = field(default_factory=dict)  #: message count per topic

    @property
    def frame_t_s(self) -> np.ndarray:
        return np.array([p["t_s"] for p in self.particles])

    @functools.cached_property
    def resolved_scenario(self) -> Scenario:
        """The stored scenario as the :class:`~silo_io.scenario.Scenario` that ran (keys added
        since the log was written take their defaults); a stored scenario that is not one is
        a :class:`RunLogError` naming what is wrong."""
        try:
            return Scenario.from_dict(self.scenario)
        except (TypeError, ValueError, AttributeError) as exc:
            raise RunLogError(f"the log's stored scenario is not a scenario ({exc})") from None


def read_run(path: str | Path, *, particles: bool | str = True, fields: bool = True) -> RunLog:
    """Read a run's MCAP, complete or cut short by a crash.

    Parameters
    ----------
    path : the MCAP file
    particles : decode the /particles frames (``"first"``: only the first, the settled bed when
        the outlet opens; False: none, for speed when only exits and truth summaries are wanted)
    fields : decode the /truth/fields grids

    Returns
    -------
    RunLog

    Raises
    ------
    RunLogError
        naming the file and what is wrong
    """
    log = RunLog()
    exits: dict[str, list] = {"t_s": [], "id": [], "x0_m": [], "z0_m": [], "tracer": []}
    channels: dict[int, str] = {}
    try:
        size = Path(path).stat().st_size
        f = open(path, "rb")  # noqa: SIM115 - the reader keeps it open, closed below
    except OSError as exc:
        raise RunLogError(f"{path}: cannot read run log ({exc.strerror})") from None
    with f:
        if f.read(len(MAGIC)) != MAGIC:
            raise RunLogError(f"{path}: not an MCAP run log (bad magic bytes at byte 0)")
        closed = size >= 2 * len(MAGIC) and _ends_with_magic(f, size)
        f.seek(0)
        reader = StreamReader(f, record_size_limit=size + 1, validate_crcs=True)
        try:
            for rec in reader.records:
                if isinstance(rec, Channel):
                    channels[rec.id] = rec.topic
                elif isinstance(rec, Message):
                    topic = channels[rec.channel_id]
                    log.messages[topic] = log.messages.get(topic, 0) + 1
                    log.reached_t_s = max(log.reached_t_s, rec.log_time * 1e-9)
                    _dispatch(log, exits, topic, rec.data, particles, fields)
                elif isinstance(rec, Metadata):
                    if rec.name == C.METADATA_SCENARIO:
                        log.scenario = json.loads(rec.metadata["scenario_json"])
                        log.seed = int(rec.metadata["seed"])
                        log.versions = json.loads(rec.metadata.get("versions", "{}"))
                    elif rec.name == C.METADATA_SUMMARY and log.summary is None:
                        log.summary = _summary(rec.metadata["summary_json"])
                elif isinstance(rec, Attachment) and rec.name == C.ATTACHMENT_SCENARIO:
                    log.scenario_toml = rec.data.decode()
                elif isinstance(rec, Footer):
                    log.complete = True
        except (EOFError, struct.error, McapError) as exc:
            # The end of a killed run's file; in a closed file, a damaged length or record.
            if closed:
                raise RunLogError(_damage(path, f.tell(), exc)) from None
        except SummaryError as exc:  # a summary that breaks its contract: name the key
            raise RunLogError(f"{path}: {exc}") from None
        except Exception as exc:  # a CRC mismatch, undecodable data: damage, never a log
            raise RunLogError(_damage(path, f.tell(), exc)) from None
    log.integrity = "complete" if log.complete else "truncated"
    if log.complete and not closed:
        raise RunLogError(_damage(path, size, ValueError("footer without the closing magic")))
    log.exits = {
        k: (np.array(v, dtype=np.int64 if k == "id" else float) if k != "tracer" else v)
        for k, v in exits.items()
    }
    return log


def _summary(text: str) -> RunSummary:
    return RunSummary.from_dict(json.loads(text), f"metadata {C.METADATA_SUMMARY}")


class RunLogError(ValueError):
    """A run log that is not an MCAP file or is damaged (one line: file, byte offset, what)."""


MAGIC = b"\x89MCAP0\r\n"


def _ends_with_magic(f, size: int) -> bool:
    f.seek(size - len(MAGIC))
    return f.read(len(MAGIC)) == MAGIC


def _damage(path, offset: int, exc: Exception) -> str:
    what = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return f"{path}: corrupted run log near byte {offset} ({type(exc).__name__}: {what[:120]})"


def _dispatch(
    log: RunLog, exits: dict, topic: str, data: bytes, particles: bool, fields: bool
) -> None:
    if topic == C.TOPIC_PARTICLES:
        if particles is True or (particles == "first" and not log.particles):
            log.particles.append(C.decode_particles(data))
    elif topic == C.TOPIC_FIELDS:
        if fields:
            log.fields.append(C.decode_fields(data))
    elif topic == C.TOPIC_SCENE:
        pass
    else:
        msg = C.decode_json(data)
        if topic == C.TOPIC_EXITS:
            for k in exits:
                exits[k].extend(msg[k])
        elif topic == C.TOPIC_GEOMETRY:
            log.geometry = msg
        elif topic == C.TOPIC_TRACERS:
            log.tracers = msg["tracers"]
        elif topic == C.TOPIC_DISCHARGE:
            log.discharge.append(msg)
        elif topic == C.TOPIC_SURFACE:
            log.surface.append(msg)
        elif topic == C.TOPIC_FCB:
            log.fcb.append(msg)
        elif topic == C.TOPIC_DILATION:
            log.dilation.append(msg)
        elif topic == C.TOPIC_SUMMARY:
            log.summary = RunSummary.from_dict(msg, f"topic {C.TOPIC_SUMMARY}")


@dataclass(frozen=True)
class RunInspection:
    """A run log's vital signs (:func:`inspect_run`, ``silo inspect``).

    Attributes
    ----------
    file : the log's path
    integrity : "complete", "truncated", "corrupted" or "empty"
    error : what is wrong with a corrupted or empty log (None otherwise)
    complete : the log was closed by its writer
    reached_t_s : the last simulated time it holds [s]
    messages : message count per topic
    frames : truth frames (particle snapshots) [-]
    exits : particles recorded leaving [-]
    scenario, seed : the run's scenario name and seed
    summary : the log holds a run summary
    """

    file: str
    integrity: str
    error: str | None = None
    complete: bool = False
    reached_t_s: float = 0.0
    messages: dict = field(default_factory=dict)
    frames: int = 0
    exits: int = 0
    scenario: str | None = None
    seed: int | None = None
    summary: bool = False


def inspect_run(path: str | Path) -> RunInspection:
    """A run log's vital signs without decoding the bulky topics.

    Parameters
    ----------
    path : the MCAP file

    Returns
    -------
    RunInspection
    """
    try:
        log = read_run(path, particles=False, fields=False)
    except RunLogError as exc:
        return RunInspection(str(path), "corrupted", str(exc))
    if not sum(log.messages.values()) and not log.scenario:
        # a valid start and nothing after it: killed at once, or not a run log at all
        return RunInspection(
            str(path), "empty", "an MCAP file without a message or a scenario; nothing to read"
        )
    return RunInspection(
        file=str(path),
        integrity=log.integrity,
        complete=log.complete,
        reached_t_s=log.reached_t_s,
        messages=dict(sorted(log.messages.items())),
        frames=log.messages.get(C.TOPIC_PARTICLES, 0),
        exits=int(len(log.exits.get("id", []))),
        scenario=log.scenario.get("name"),
        seed=log.seed,
        summary=log.summary is not None,
    )
