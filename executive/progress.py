"""Progress of a long command that works through a list (scans to render, analyse or train on).

On a terminal, a tqdm bar on stderr (done/total, rate, elapsed, ETA), with each item's line printed
above it. Elsewhere (a pipe, a CI log, a test) nothing is redrawn: one line per item on stderr, so the
log reads as a list. Results stay on stdout either way, so ``ironing ... | jq`` sees JSON only.
"""

from __future__ import annotations

import sys
from typing import IO

from tqdm import tqdm


class ItemProgress:
    """``with ItemProgress(total, "render") as p: ... p.done("seed-3: 4 wrinkles")``."""

    def __init__(self, total: int, what: str, unit: str = "scan", stream: IO[str] | None = None,
                 tty: bool | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.total = total
        self.count = 0
        self.tty = self.stream.isatty() if tty is None else tty
        self.bar = tqdm(total=total, desc=what, unit=unit, file=self.stream, dynamic_ncols=True,
                        leave=False) if self.tty else None

    def done(self, line: str) -> None:
        """One item finished: its line, then the bar one step on."""
        self.count += 1
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
            self.bar.update(1)
        else:
            self.stream.write(f"[{self.count:>{len(str(self.total))}}/{self.total}] {line}\n")
            self.stream.flush()

    def note(self, line: str) -> None:
        """A line that is not an item (``fitting the classifier ...``)."""
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
        else:
            self.stream.write(line + "\n")
            self.stream.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> "ItemProgress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
