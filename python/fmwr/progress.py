"""A tiny progress bar on stderr, without dependencies.

It draws only when the stream is a terminal (and ``enabled`` is not False), so
logs, pipes and tests stay clean::

    with Progress(16, "simulating") as bar:
        for job in jobs:
            bar.update(note=job.name)   # one step done

Redraws are limited to about 20 per second; ``close`` ends the line.
"""
from __future__ import annotations

import sys
import time
from typing import IO, Any, Optional

__all__ = ["Progress"]


class Progress:
    """A one-line bar ``desc [#####.....] k/n note  elapsed``.

    Args:
        total: number of steps (≥ 0).
        desc: text before the bar.
        stream: where to draw (default ``sys.stderr``).
        enabled: False to stay silent; None (default) to draw only on a TTY.
        width: bar width in characters.
    """

    def __init__(self, total: int, desc: str = "", *, stream: Optional[IO[str]] = None,
                 enabled: Optional[bool] = None, width: int = 28) -> None:
        self.total = max(int(total), 0)
        self.desc = desc
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = bool(enabled)
        self.width = max(int(width), 5)
        self.done = 0
        self.note = ""
        self._t0 = time.monotonic()
        self._last = 0.0
        self._drawn = 0
        self._closed = False

    def __enter__(self) -> "Progress":
        self._draw(force=True)
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def update(self, n: int = 1, note: Optional[str] = None) -> None:
        """Mark ``n`` more steps done; ``note`` names the current item."""
        self.done = min(self.done + int(n), self.total) if self.total else self.done + int(n)
        if note is not None:
            self.note = note
        self._draw(force=self.done >= self.total)

    def set_note(self, note: str) -> None:
        """Show what is being worked on without advancing."""
        self.note = note
        self._draw()

    def _line(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        fill = int(round(frac * self.width))
        bar = "#" * fill + "." * (self.width - fill)
        el = time.monotonic() - self._t0
        note = self.note if len(self.note) <= 32 else self.note[:31] + "…"
        head = f"{self.desc} " if self.desc else ""
        return f"{head}[{bar}] {self.done}/{self.total} {note}  {el:.1f} s"

    def _draw(self, force: bool = False) -> None:
        if not self.enabled or self._closed:
            return
        now = time.monotonic()
        if not force and now - self._last < 0.05:
            return
        self._last = now
        line = self._line()
        pad = " " * max(self._drawn - len(line), 0)
        self.stream.write("\r" + line + pad)
        self.stream.flush()
        self._drawn = len(line)

    def close(self) -> None:
        """Draw the final state and end the line (idempotent)."""
        if self._closed:
            return
        if self.enabled:
            self._draw(force=True)
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True
