"""The scenario schema, declared once: each scenario key is one dataclass field whose metadata
(:func:`key`) gives its help, unit and limits; its type and default are the field's own.

One declaration drives everything a key needs (issue 13 item 5):

- reading and validating a TOML table, with the one-line errors of
  :class:`~silo_io.toml_section.Section` (:func:`read_fields`);
- the JSON round trip between a scenario object and the resolved scenario stored in every
  log (:func:`from_plain`, the inverse of :func:`dataclasses.asdict`);
- the reference page of every key, ``docs/scenario_keys.md``, and ``silo scenarios --keys``
  (:func:`key_reference`).

Why a field table and not pydantic (or attrs/cattrs): the scenario's checks that matter most
are across keys (outlet against particle size, fill against wall height, the tracer template
against the fill), which stay hand-written either way; the per-key checks are five kinds of
limit that :class:`~silo_io.toml_section.Section` already words as one-line errors naming
``[section].key``, with the "wrong unit" hint, and the tests hold those words. A field table
on the standard library's dataclasses keeps them, keeps the frozen dataclasses every module
already uses (``dataclasses.replace``, ``asdict``), and adds no dependency to the contracts
(``silo_io/``), which the simulator and every analysis share.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import MISSING, dataclass
from typing import Any

from .toml_section import Section


@dataclass(frozen=True)
class KeySpec:
    """What a scenario key means and what it may be (the field's metadata ``"key"``)."""

    help: str
    unit: str = ""  #: SI unit, as in the key's name ("m", "s", "deg", ...); "" for none
    positive: bool = False
    nonneg: bool = False
    lo: float | None = None
    hi: float | None = None
    choices: tuple | None = None
    toml: str | None = None  #: the TOML key when it differs from the field name
    read: bool = True  #: False: documented here, read by the section's own code

    def limits(self) -> str:
        """The limits in words, for the reference page.

        Returns
        -------
        str
        """
        parts = []
        if self.positive:
            parts.append("> 0")
        if self.nonneg:
            parts.append(">= 0")
        if self.lo is not None or self.hi is not None:
            parts.append(f"[{self.lo}, {self.hi}]")
        if self.choices:
            parts.append(" / ".join(f"`{c}`" for c in self.choices))
        return ", ".join(parts)


def key(help: str, default: Any = MISSING, **spec) -> Any:
    """A scenario key: a dataclass field with its :class:`KeySpec`.

    Parameters
    ----------
    help : what the key means (the reference page and ``--help``)
    default : its default (none: required)
    **spec : :class:`KeySpec`'s ``unit``, ``positive``, ``nonneg``, ``lo``, ``hi``,
        ``choices``, ``toml``, ``read``

    Returns
    -------
    dataclasses.Field
    """
    return dataclasses.field(default=default, metadata={"key": KeySpec(help, **spec)})


def spec_of(f: dataclasses.Field) -> KeySpec | None:
    """A field's :class:`KeySpec`.

    Parameters
    ----------
    f : a dataclass field

    Returns
    -------
    KeySpec or None
        None for a field that is not a scenario key
    """
    return f.metadata.get("key")


def _hints(cls) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _split_optional(tp) -> tuple[Any, bool]:
    """(the type, whether None is allowed) of ``X | None``."""
    args = typing.get_args(tp)
    if (typing.get_origin(tp) in (typing.Union, types.UnionType)) and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return rest[0], True
    return tp, False


def read_fields(cls, sec: Section, only: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Read the keys of ``cls`` from one TOML table, each checked against its :class:`KeySpec`;
    nested dataclasses are sub-tables (absent: None). The caller checks across keys, then
    builds the object.

    Parameters
    ----------
    cls : the dataclass
    sec : the TOML table
    only : the fields to read (default: all)

    Returns
    -------
    dict
        field name -> value
    """
    hints = _hints(cls)
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        spec = spec_of(f)
        if spec is None or not spec.read or (only is not None and f.name not in only):
            continue
        tp, optional = _split_optional(hints[f.name])
        name = spec.toml or f.name
        if dataclasses.is_dataclass(tp):
            sub = sec.sub(name)
            out[f.name] = None if sub is None else read_table(tp, sub)
            continue
        default = None if optional and f.default is MISSING else f.default
        default = ... if default is MISSING else default
        if typing.get_origin(tp) is tuple:
            out[f.name] = sec.numbers(name, default, nonneg=spec.nonneg)
            continue
        out[f.name] = sec.get(
            name,
            tp,
            default,
            positive=spec.positive,
            nonneg=spec.nonneg,
            lo=spec.lo,
            hi=spec.hi,
            choices=spec.choices,
        )
    return out


def read_table(cls, sec: Section):
    """A table whose keys need no check across keys: read every field of ``cls``, refuse unknown
    keys, build the object.

    Parameters
    ----------
    cls : the dataclass
    sec : the TOML table

    Returns
    -------
    object
        an instance of ``cls``
    """
    values = read_fields(cls, sec)
    sec.done()
    return cls(**values)


def from_plain(cls, data: dict[str, Any]):
    """The object of type ``cls`` from plain data (:func:`dataclasses.asdict`'s output, or the
    JSON of a stored scenario): nested dataclasses rebuilt, lists made tuples.

    Parameters
    ----------
    cls : the dataclass
    data : the plain data

    Returns
    -------
    object
        an instance of ``cls``
    """
    hints = _hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name not in data:
            continue  # a field added since the log was written: its default
        tp, _ = _split_optional(hints[f.name])
        v = data[f.name]
        if v is not None and dataclasses.is_dataclass(tp):
            v = from_plain(tp, v)
        elif v is not None and typing.get_origin(tp) is tuple:
            v = tuple(v)
        kwargs[f.name] = v
    return cls(**kwargs)


def _type_name(tp) -> str:
    tp, optional = _split_optional(tp)
    if typing.get_origin(tp) is tuple:
        name = "list of numbers"
    elif dataclasses.is_dataclass(tp):
        name = "table"
    else:
        name = {float: "number", int: "integer", str: "string", bool: "true/false"}[tp]
    return name + (" (optional)" if optional else "")


def key_reference(sections: list[tuple[str, type]]) -> list[str]:
    """Markdown reference of every key: one table per section.

    Parameters
    ----------
    sections : ``(section name, dataclass)`` pairs

    Returns
    -------
    list of str
    """
    lines = []
    for section, cls in sections:
        hints = _hints(cls)
        lines += [f"### `[{section}]`", "", "| key | type | default | unit | limits | meaning |"]
        lines.append("|---|---|---|---|---|---|")
        for f in dataclasses.fields(cls):
            spec = spec_of(f)
            if spec is None:
                continue
            default = "required" if f.default is MISSING else f"`{f.default!r}`"
            if f.default is None:
                default = "none"
            lines.append(
                f"| `{spec.toml or f.name}` | {_type_name(hints[f.name])} | {default} | "
                f"{spec.unit} | {spec.limits()} | {spec.help} |"
            )
        lines.append("")
    return lines
