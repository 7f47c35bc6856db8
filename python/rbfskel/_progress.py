"""Progress bars for ``skeletonize(progress=True)``: tqdm's when it is
installed, else one plain line on stderr rewritten in place. The Rust
pipeline calls ``start``, ``advance`` and ``finish`` (``advance`` at most
every 100 ms)."""

from __future__ import annotations

import sys


class _TqdmBar:
    def __init__(self, tqdm):
        self._tqdm = tqdm
        self._bar = None

    def start(self, stage: str, total: int) -> None:
        self._bar = self._tqdm(total=total, desc=stage, leave=False, file=sys.stderr)

    def advance(self, n: int) -> None:
        if self._bar is not None:
            self._bar.update(n)

    def finish(self) -> None:
        if self._bar is not None:
            self._bar.update(self._bar.total - self._bar.n)
            self._bar.close()
            self._bar = None


class _LineBar:
    def __init__(self, stream=None):
        self._stream = stream or sys.stderr
        self._stage, self._total, self._done = "", 0, 0

    def _draw(self, end: str = "") -> None:
        self._stream.write(f"\r{self._stage:24} {self._done}/{self._total}{end}")
        self._stream.flush()

    def start(self, stage: str, total: int) -> None:
        self._stage, self._total, self._done = stage, total, 0
        self._draw()

    def advance(self, n: int) -> None:
        self._done += n
        self._draw()

    def finish(self) -> None:
        self._done = self._total
        self._draw("\n")


def make_progress(progress):
    """The receiver of a run's progress: None for ``False``, a bar for
    ``True``, or the caller's own object with the three methods."""
    if progress is False or progress is None:
        return None
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return _LineBar()
        return _TqdmBar(tqdm)
    if all(callable(getattr(progress, m, None)) for m in ("start", "advance", "finish")):
        return progress
    raise TypeError("progress must be True, False, or an object with start, advance and finish methods")
