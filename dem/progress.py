"""Progress display for long runs: simulated time, particles left and ETA (tqdm, stderr)."""

from __future__ import annotations

import sys

from tqdm import tqdm


class Progress:
    """A two-phase bar: filling/settling, then discharge.

    The discharge bar counts particles expected to leave (the fill less the dead zone
    estimated from the target angle of repose), so its ETA is the wall time until the flow
    should stop; the postfix shows simulated time and particles left.
    """

    def __init__(self, enabled: bool, name: str):
        self.enabled = enabled and sys.stderr is not None
        self.name = name
        self._bar: tqdm | None = None
        self._phase = ""

    def _ensure(self, phase: str, total: int, unit: str) -> tqdm:
        if self._phase != phase:
            if self._bar is not None:
                self._bar.close()
            self._bar = tqdm(total=total, unit=unit, desc=f"{self.name} {phase}", leave=True,
                             dynamic_ncols=True, file=sys.stderr, mininterval=0.5)
            self._phase = phase
        return self._bar

    def fill(self, t_s: float, added: int, total: int, rms_m_per_s: float) -> None:
        if not self.enabled:
            return
        bar = self._ensure("fill", total, "particles")
        bar.set_postfix_str(f"t={t_s:.2f} s rms speed={rms_m_per_s:.3g} m/s", refresh=False)
        bar.update(added - bar.n)

    def discharge(self, t_s: float, left: int, out: int, expected_out: int) -> None:
        if not self.enabled:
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

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
