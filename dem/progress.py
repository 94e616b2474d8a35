"""Progress display for long runs: simulated time, particles left and ETA.

On a terminal, tqdm bars on stderr. Off a terminal (CI, ``nohup``, a file) a bar's redraws
would fill the log, so one short line every :data:`LINE_PERIOD_S` seconds instead.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from tqdm import tqdm

#: Seconds between progress lines when stderr is not a terminal.
LINE_PERIOD_S = 15.0


def on_terminal() -> bool:
    """Whether stderr is a terminal (bars) rather than a log (periodic lines).

    Returns
    -------
    bool
    """
    return sys.stderr is not None and sys.stderr.isatty()


class LineReporter:
    """At most one line every ``period_s`` on stderr (the first at once), for logs."""

    def __init__(self, period_s: float = LINE_PERIOD_S):
        self.period_s = period_s
        self._last = -float("inf")

    def __call__(self, text: str, force: bool = False) -> bool:
        now = time.monotonic()
        if not force and now - self._last < self.period_s:
            return False
        self._last = now
        print(text, file=sys.stderr, flush=True)
        return True


class Progress:
    """A two-phase bar: filling/settling, then discharge.

    The discharge bar counts particles expected to leave (the fill less the dead zone
    estimated from the target angle of repose), so its ETA is the wall time until the flow
    should stop; the postfix shows simulated time and particles left.
    """

    def __init__(self, enabled: bool, name: str, status_path: str | Path | None = None):
        self.enabled = enabled and sys.stderr is not None
        self.name = name
        self._bar: tqdm | None = None
        self._phase = ""
        self._lines = None if on_terminal() else LineReporter()
        self._t0 = time.monotonic()
        # a small JSON beside the run, rewritten at most once a second: how a run on another
        # process (a Dask worker) shows its progress to whoever started it
        self.status_path = Path(status_path) if status_path else None
        self._last_status = 0.0

    def _status(self, **state) -> None:
        if self.status_path is None:
            return
        now = time.monotonic()
        if now - self._last_status < 1.0 and not state.get("final"):
            return
        self._last_status = now
        tmp = self.status_path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"name": self.name, **state}))
        tmp.replace(self.status_path)

    def _ensure(self, phase: str, total: int, unit: str) -> tqdm:
        if self._phase != phase:
            if self._bar is not None:
                self._bar.close()
            self._bar = tqdm(
                total=total,
                unit=unit,
                desc=f"{self.name} {phase}",
                leave=True,
                dynamic_ncols=True,
                file=sys.stderr,
                mininterval=0.5,
            )
            self._phase = phase
        return self._bar

    def fill(self, t_s: float, added: int, total: int, rms_m_per_s: float) -> None:
        """Report the fill's progress (a bar, or a line every period off a terminal, and the status
        file).

        Parameters
        ----------
        t_s : simulated time [s]
        added : particles poured so far
        total : particles to pour
        rms_m_per_s : the particles' RMS speed [m/s]
        """
        self._status(phase="fill", t_s=t_s, done=added, total=total)
        if not self.enabled:
            return
        if self._lines is not None:
            self._lines(
                f"{self.name} fill: t={t_s:.2f} s, {added}/{total} particles, rms speed "
                f"{rms_m_per_s:.3g} m/s ({time.monotonic() - self._t0:.0f} s)"
            )
            return
        bar = self._ensure("fill", total, "particles")
        bar.set_postfix_str(f"t={t_s:.2f} s rms speed={rms_m_per_s:.3g} m/s", refresh=False)
        bar.update(added - bar.n)

    def discharge(self, t_s: float, left: int, out: int, expected_out: int) -> None:
        """Report the discharge's progress (a bar, or a line every period, and the status file).

        Parameters
        ----------
        t_s : simulated time since opening [s]
        left : particles still in the silo
        out : particles out so far
        expected_out : particles expected to leave
        """
        self._status(phase="discharge", t_s=t_s, done=out, total=max(expected_out, out), left=left)
        if not self.enabled:
            return
        if self._lines is not None:
            self._lines(
                f"{self.name} discharge: t={t_s:.1f} s, {out}/{max(expected_out, out)} "
                f"out, {left} left ({time.monotonic() - self._t0:.0f} s)"
            )
            return
        bar = self._ensure("discharge", max(expected_out, out), "particles")
        if out > bar.total:
            bar.total = out
        bar.set_postfix_str(f"t={t_s:.1f} s left={left}", refresh=False)
        bar.update(out - bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
