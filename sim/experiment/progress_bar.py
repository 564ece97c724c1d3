"""A one-line progress bar for the experiment's runs, rewritten in place on a stream (stderr)."""

from __future__ import annotations

import sys
from typing import TextIO


class ProgressBar:
    """`[#####.....] 12/30 runs, 2 failed` on a stream, rewritten in place."""

    def __init__(self, total: int, stream: TextIO | None = None, width: int = 30) -> None:
        self.total, self.done, self.failed = total, 0, 0
        self.stream = sys.stderr if stream is None else stream
        self.width = width

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += int(failed)
        self.draw()

    def text(self) -> str:
        filled = round(self.width * self.done / self.total) if self.total else self.width
        return f"[{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} runs, {self.failed} failed"

    def draw(self) -> None:
        end = "\n" if self.done >= self.total else ""
        print("\r" + self.text(), end=end, file=self.stream, flush=True)
