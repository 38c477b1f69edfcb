"""What a person watching a terminal sees: the batch's progress bar and a
single run's current stage. Both only on a terminal (``isatty``), so logs
of scripted runs stay clean; the caller decides (``--quiet``)."""

from __future__ import annotations

import os
import sys

__all__ = ["show_progress", "BatchBar", "StageLine", "STAGE_TEXT"]

#: Pipeline stage -> what the stage line says.
STAGE_TEXT = {"intake": "reading, cleaning, orienting", "features": "feature points and joints",
              "wireframe": "wire frame", "sweep": "sweep surface", "measure": "measurements",
              "write": "writing"}


def show_progress(stream=None, quiet: bool = False) -> bool:
    """Whether to draw progress on ``stream`` (stderr): a terminal, not quiet."""
    stream = sys.stderr if stream is None else stream
    try:
        return not quiet and stream.isatty()
    except (AttributeError, ValueError):
        return False


class BatchBar:
    """tqdm bar of a batch on stderr: bodies done of those to run, ok /
    failed counts, rate and ETA (tqdm's)."""

    def __init__(self, stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.bar = None
        self.ok = self.bad = self.skipped = 0

    def start(self, total: int, skipped: int) -> None:
        from tqdm import tqdm

        self.skipped = skipped
        # A terminal that reports no size (a fresh pty, `script`) would get
        # a bar of width 0, that is none.
        try:
            cols, rows = os.get_terminal_size(self.stream.fileno())
        except (AttributeError, OSError, ValueError):
            cols = rows = 0
        sized = cols > 0 and rows > 0
        self.bar = tqdm(total=total - skipped, file=self.stream, unit="body", desc="o3dbody batch",
                        dynamic_ncols=sized, ncols=None if sized else 100,
                        nrows=None if sized else 24, smoothing=0.1)
        self._postfix()

    def _postfix(self, refresh: bool = True) -> None:
        parts = {"ok": self.ok, "failed": self.bad}
        if self.skipped:
            parts["skipped"] = self.skipped
        self.bar.set_postfix(parts, refresh=refresh)

    def update(self, row) -> None:
        if row.status == "ok":
            self.ok += 1
        else:
            self.bad += 1
        if self.bar is not None:
            self._postfix(refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class StageLine:
    """``o3dbody: <label>: <stage> ...`` on one terminal line, rewritten at
    each stage (the pipeline's ``progress`` callback) and wiped at the end."""

    def __init__(self, label: str, stream=None):
        self.label = label
        self.stream = sys.stderr if stream is None else stream

    def __call__(self, stage: str) -> None:
        text = STAGE_TEXT.get(stage, stage)
        self.stream.write(f"\r\x1b[Ko3dbody: {self.label}: {text} ...")
        self.stream.flush()

    def clear(self) -> None:
        self.stream.write("\r\x1b[K")
        self.stream.flush()
