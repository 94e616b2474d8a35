"""Output folders that never lose or mix runs (issue 12 item 1).

- :func:`staged` : ``silo run`` writes into a hidden sibling ``.<out>.partial-<pid>`` and
  renames it into place only when everything is written (log closed, table and summary,
  figures last). An interrupted run leaves ``--out`` as it was and its own files under
  ``<out>.interrupted-<UTC time>``. A ``--out`` that already holds a run is refused unless
  ``overwrite``; with it every file of the earlier run goes, so files of an earlier repeat
  count never stay beside the new ones. Anything else in ``--out`` (other folders) is left
  alone: a run never deletes what it did not write.
- :func:`locked` : a lock file (``O_EXCL``, holding the owner's pid and host) so two
  processes cannot write the same folder; a lock whose process is gone is stale and taken
  over; otherwise the second waits up to ``wait_s`` and then refuses in one line.
- :func:`slug` : a scenario name made a safe file name (no ``/``, ``..``, newlines, empty).
- :func:`write_whole` : a text file replaced whole or not at all (the combined scorecard).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import time
from contextlib import contextmanager
from pathlib import Path


class OutputError(RuntimeError):
    """An output folder that cannot be used as asked (one line)."""


def slug(name: str) -> str:
    """A name as a safe file name: characters other than letters, digits, ``.``, ``_`` and ``-``
    become ``-``; leading dots and dashes go (no ``..``, no hidden files).

    Parameters
    ----------
    name : the name

    Returns
    -------
    str
    """
    s = re.sub(r"[^A-Za-z0-9._-]+", "-", name.strip())
    s = re.sub(r"\.{2,}", ".", s).lstrip(".-").rstrip("-")
    if not s:
        raise OutputError(f"scenario name {name!r}: expected letters or digits for a file name")
    return s[:100]


def holds_run(folder: Path) -> bool:
    """Whether a folder holds a run's files (:func:`run_files`).

    Parameters
    ----------
    folder : the folder

    Returns
    -------
    bool
    """
    return folder.is_dir() and bool(run_files(folder))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextmanager
def locked(target: Path, wait_s: float = 0.0, poll_s: float = 0.5):
    """Hold ``<target>.lock`` for the block (module docstring).

    Parameters
    ----------
    target : the folder (or file) to lock
    wait_s : how long to wait for another holder [s] (0: refuse at once); a lock whose process
        died is stale and taken over
    poll_s : how often to look [s]

    Yields
    ------
    pathlib.Path
        the lock file

    Raises
    ------
    OutputError
        naming the process that holds the lock
    """
    lock = target.with_name(target.name + ".lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    deadline = time.monotonic() + wait_s
    me = {"pid": os.getpid(), "host": socket.gethostname()}
    while True:
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            with os.fdopen(fd, "w") as f:
                json.dump(me, f)
            break
        except FileExistsError:
            try:
                owner = json.loads(lock.read_text())
            except (OSError, ValueError):
                owner = {}
            if owner.get("host") == me["host"] and not _alive(int(owner.get("pid", -1))):
                lock.unlink(missing_ok=True)  # stale: its process is gone
                continue
            if time.monotonic() >= deadline:
                raise OutputError(
                    f"{target}: in use by process {owner.get('pid', '?')} on "
                    f"{owner.get('host', '?')} (lock {lock}); wait for it or "
                    f"remove the lock if that process is gone"
                ) from None
            time.sleep(poll_s)
    try:
        yield lock
    finally:
        lock.unlink(missing_ok=True)


@contextmanager
def staged(out: Path, overwrite: bool = False):
    """A fresh staging folder, moved to ``out`` when the block ends normally.

    Refuses an ``out`` that is a file, or that holds a run when ``overwrite`` is false. On an
    exception the staging folder is kept as ``<out>.interrupted-<UTC time>`` (its name says
    so) and ``out`` is untouched.

    Parameters
    ----------
    out : the output folder
    overwrite : replace a run already in ``out``

    Yields
    ------
    pathlib.Path
        the staging folder

    Raises
    ------
    OutputError
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out}: is a file; expected a folder")
    if holds_run(out) and not overwrite:
        raise OutputError(
            f"--out {out}: already holds a run; give another --out, or --overwrite to replace it"
        )
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"--out {out}: cannot create folder ({exc.strerror})") from None
    with locked(out):
        stage = out.with_name(f".{out.name}.partial-{os.getpid()}")
        shutil.rmtree(stage, ignore_errors=True)
        try:
            stage.mkdir()
        except OSError as exc:
            raise OutputError(f"--out {out}: cannot write beside it ({exc.strerror})") from None
        try:
            yield stage
        except BaseException as exc:
            kept = out.with_name(
                f"{out.name}.interrupted-{time.strftime('%Y%m%dT%H%M%S', time.gmtime())}"
            )
            stage.rename(kept)
            raise InterruptedRun(kept, exc) from exc
        _install(stage, out)


def run_files(folder: Path) -> list[Path]:
    """The files a run writes into its folder (nothing else there is touched).

    Parameters
    ----------
    folder : the folder

    Returns
    -------
    list of pathlib.Path
    """
    pats = (
        "summary.json",
        "residence_times.csv",
        "run.mcap",
        "run.png",
        "run_seed*.mcap",
        "run_seed*.png",
    )
    return sorted({p for pat in pats for p in folder.glob(pat)})


def _install(stage: Path, out: Path) -> None:
    """Put the finished ``stage`` in place of ``out``: one rename when ``out`` is absent or
    empty; otherwise the earlier run's files (only those) move aside, the new ones move in,
    and other contents of ``out`` (other runs' folders, notes) stay as they are."""
    if not out.exists() or not any(out.iterdir()):
        if out.exists():
            out.rmdir()
        stage.rename(out)
        return
    old = out.with_name(f".{out.name}.old-{os.getpid()}")
    old.mkdir(exist_ok=True)
    for f in run_files(out):
        f.rename(old / f.name)
    for f in stage.iterdir():
        f.rename(out / f.name)
    stage.rmdir()
    shutil.rmtree(old, ignore_errors=True)


class InterruptedRun(Exception):
    """A staged run that did not finish; ``kept`` is where its files are."""

    def __init__(self, kept: Path, cause: BaseException):
        super().__init__(str(kept))
        self.kept, self.cause = kept, cause


def write_whole(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` whole or not at all: into a sibling ``.tmp`` first, then
    renamed over it, so an interrupted write leaves the old file as it was.

    Parameters
    ----------
    path : the file
    text : its new content

    Returns
    -------
    pathlib.Path
        ``path``
    """
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path
