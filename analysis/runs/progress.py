"""Sweep progress on a stream: a bar on a terminal, a plain line every few seconds otherwise."""

from __future__ import annotations

import sys
import time


class Progress:
    """A progress bar on a terminal, plain lines every ``every_s`` seconds otherwise."""

    def __init__(self, label: str, total: int, stream=None, every_s: float = 10.0):
        self.label, self.total, self.done = label, max(total, 1), 0
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every_s = every_s
        self.t0 = self.last = time.monotonic()

    def advance(self, n: int, force: bool = False) -> None:
        self.done += n
        now = time.monotonic()
        if self.tty:
            width = 30
            frac = min(self.done / self.total, 1.0)
            bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
            self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} ({now - self.t0:.0f} s)")
            self.stream.flush()
        elif force or now - self.last >= self.every_s:
            self.stream.write(f"{self.label}: {self.done}/{self.total} trials, {now - self.t0:.0f} s\n")
            self.stream.flush()
            self.last = now

    def finish(self) -> None:
        if self.tty:
            self.stream.write("\n")
        else:
            self.advance(0, force=True)
