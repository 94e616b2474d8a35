"""Reading one TOML table with one-line errors naming ``[section].key`` and what was expected."""

from __future__ import annotations

import math
import tomllib
from typing import Any


class ScenarioError(ValueError):
    """A scenario file is malformed or describes an impossible set-up."""


class Section:
    """Reads keys from one TOML table, remembering which were used."""

    def __init__(self, where: str, name: str, table: Any):
        self.where, self.name = where, name
        if not isinstance(table, dict):
            self.fail("", f"expected a table, got {type(table).__name__}")
        self.table = table
        self.used: set[str] = set()

    def fail(self, key: str, what: str):
        """Raise the one-line error of a key.

        Parameters
        ----------
        key : the key ("" for the table itself)
        what : what was expected

        Raises
        ------
        ScenarioError
            ``<source>: [<table>].<key>: <what>``
        """
        label = self.name or "top level"
        loc = f"[{label}].{key}" if key else f"[{label}]"
        raise ScenarioError(f"{self.where}: {loc}: {what}")

    def get(
        self,
        key: str,
        kind: type,
        default: Any = ...,
        *,
        positive=False,
        nonneg=False,
        lo: float | None = None,
        hi: float | None = None,
        choices=None,
    ):
        """One key's value, checked; a key given in another unit's name gets the "wrong unit" hint.

        Parameters
        ----------
        key : the key
        kind : its type (int, float, str, bool)
        default : the value when absent (none: required)
        positive, nonneg : the number must be > 0, >= 0
        lo, hi : the number's bounds
        choices : the values allowed

        Returns
        -------
        object
            the value (an int given for a float made float)

        Raises
        ------
        ScenarioError
        """
        self.used.add(key)
        if key not in self.table:
            if default is ...:
                stem = _stem(key)
                for other in self.table:
                    if other != key and _stem(other) == stem:  # the key, in another unit
                        self.fail(other, f"wrong unit; expected {key} in SI units")
                self.fail(key, f"missing; expected {_kind_name(kind)}")
            return default
        value = self.table[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is int and isinstance(value, bool) or not isinstance(value, kind):
            self.fail(key, f"expected {_kind_name(kind)}, got {value!r}")
        if kind in (int, float):
            if not math.isfinite(value):
                self.fail(key, f"expected a finite number, got {value!r}")
            if positive and value <= 0:
                self.fail(key, f"expected a positive number, got {value!r}")
            if nonneg and value < 0:
                self.fail(key, f"expected a number >= 0, got {value!r}")
            if lo is not None and value < lo or hi is not None and value > hi:
                self.fail(key, f"expected {_kind_name(kind)} in [{lo}, {hi}], got {value!r}")
        if choices is not None and value not in choices:
            self.fail(key, f"expected one of {', '.join(map(repr, choices))}, got {value!r}")
        return value

    def numbers(self, key: str, default: Any = ..., *, nonneg=False) -> tuple[float, ...] | Any:
        """A non-empty list of numbers.

        Parameters
        ----------
        key : the key
        default : the value when absent (none: required)
        nonneg : every number must be >= 0

        Returns
        -------
        tuple of float

        Raises
        ------
        ScenarioError
        """
        self.used.add(key)
        if key not in self.table:
            if default is ...:
                self.fail(key, "missing; expected a list of numbers")
            return default
        value = self.table[key]
        if (
            not isinstance(value, list)
            or not value
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        ):
            self.fail(key, f"expected a non-empty list of numbers, got {value!r}")
        if nonneg and any(v < 0 for v in value):
            self.fail(key, f"expected numbers >= 0, got {value!r}")
        return tuple(float(v) for v in value)

    def sub(self, key: str) -> Section | None:
        """A sub-table.

        Parameters
        ----------
        key : its key

        Returns
        -------
        Section or None
            None when absent
        """
        self.used.add(key)
        if key not in self.table:
            return None
        return Section(self.where, f"{self.name}.{key}" if self.name else key, self.table[key])

    def done(self):
        for key in self.table:
            if key not in self.used:
                self.fail(key, _unknown_key_hint(key, self.used))


def parse_top(text: str, where: str) -> Section:
    """The top level of a TOML text as a section.

    Parameters
    ----------
    text : the TOML
    where : its source, in error messages

    Returns
    -------
    Section

    Raises
    ------
    ScenarioError
        one line, for invalid TOML
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: not valid TOML ({exc})") from None
    return Section(where, "", doc)


def _kind_name(kind: type) -> str:
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false"}[kind]


_UNIT_SUFFIXES = (
    "_mm",
    "_cm",
    "_km",
    "_ms",
    "_min",
    "_h",
    "_hr",
    "_rad",
    "_g_cm3",
    "_m",
    "_s",
    "_deg",
    "_hz",
    "_kg_m3",
    "_m2_per_s",
    "_per_s",
    "_m_per_s",
)


def _stem(key: str) -> str:
    """A key without its unit suffix: ``width_mm`` and ``width_m`` share ``width``."""
    for suf in sorted(_UNIT_SUFFIXES, key=len, reverse=True):
        if key.endswith(suf):
            return key[: -len(suf)]
    return key


def _unknown_key_hint(key: str, known: set[str]) -> str:
    stem = _stem(key)
    same_stem = sorted(k for k in known if k != key and k.startswith(stem + "_") or k == stem)
    if same_stem:
        return f"unknown key (wrong unit?); expected {' or '.join(same_stem)} in SI units"
    return f"unknown key; expected one of {', '.join(sorted(known))}"
