"""One case of the bad-input corpus, and how long it may run (:data:`HANG_S`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

HANG_S = 30


@dataclass(frozen=True)
class Case:
    id: str
    make: Callable[[Path], list[str] | Callable[[], object]]  #: argv, or a call to make
    expect: str  #: regex the one-line message must match (re.search)
    status: int = 2  #: the exit status expected of a command
    error: type | tuple = field(default=Exception)  #: the exception expected of a call
