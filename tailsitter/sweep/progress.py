"""A sweep's progress on stderr: on a terminal a tqdm bar with the rate and ETA; elsewhere
(CI, ``| tee``, a log file) a plain line at every tenth of the runs and at least every
:data:`LINE_EVERY_S` seconds, so that a log shows the sweep is alive without a bar's
carriage returns."""

from __future__ import annotations

import importlib
import time
from typing import Any, TextIO

LINE_EVERY_S = 60.0


class SweepProgress:
    """Counts finished runs (``done`` of ``total``, ``failed`` of them not ok); ``start`` runs
    were finished before (a resumed sweep) and do not count toward the rate."""

    def __init__(self, label: str, total: int, stream: TextIO, start: int = 0, failed: int = 0):
        self._label = label
        self._total = total
        self._stream = stream
        self._start = start
        self.done = start
        self.failed = failed
        self._clock = time.monotonic()
        self._last_line = self._clock
        self._tenth = self._tenths(start)
        self._bar: Any = None
        if stream.isatty():
            # Imported by name: tqdm ships no type hints (its bar is Any here either way).
            tqdm = importlib.import_module("tqdm").tqdm
            self._bar = tqdm(
                total=total,
                initial=start,
                desc=label,
                unit="run",
                file=stream,
                dynamic_ncols=True,
                leave=True,
            )
            self._bar.set_postfix_str(self._failures())

    def _tenths(self, done: int) -> int:
        return int(10 * done / self._total + 1e-9) if self._total else 10

    def _failures(self) -> str:
        return f"{self.failed} failed"

    def update(self, runs: int, failed: int) -> None:
        """``runs`` more finished, ``failed`` of them not ok."""
        self.done += runs
        self.failed += failed
        if self._bar is not None:
            self._bar.set_postfix_str(self._failures(), refresh=False)
            self._bar.update(runs)
            return
        now = time.monotonic()
        tenth = self._tenths(self.done)
        if tenth > self._tenth or now - self._last_line >= LINE_EVERY_S:
            self._tenth, self._last_line = tenth, now
            self._stream.write(self.line(now) + "\n")
            self._stream.flush()

    def line(self, now: float | None = None) -> str:
        """The plain progress line, e.g. ``hover_robustness: 40/200 runs (20%), 1 failed,
        52 s, ETA 208 s``."""
        elapsed = (time.monotonic() if now is None else now) - self._clock
        flown = self.done - self._start
        left = self._total - self.done
        eta = f", ETA {elapsed / flown * left:.0f} s" if flown and left else ""
        share = self.done / self._total if self._total else 1.0
        return (
            f"{self._label}: {self.done}/{self._total} runs ({share:.0%}), {self._failures()}, "
            f"{elapsed:.0f} s{eta}"
        )

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
