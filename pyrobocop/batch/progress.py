"""Progress of a study: a live bar on a terminal (tqdm when installed, else a one-line bar of our own) with done,
failed, remaining and the estimated time left; without a terminal one log line per task (logger
``pyrobocop.batch``, INFO); ``quiet``: a line when the study starts and a heartbeat at most every
``HEARTBEAT_S`` seconds, so a long study is never silent.

Lines logged while a bar is live (a task's warnings) go through ``Progress.log``, which takes the bar off the line,
writes the record and draws the bar again, so the two never overwrite each other."""

from __future__ import annotations

import logging
import sys
import time

from .store import TaskRecord

log = logging.getLogger("pyrobocop.batch")

#: Seconds between two heartbeat lines of a quiet study.
HEARTBEAT_S = 10.0


class Progress:
    """``bar``: True = a live bar on stderr, False = log lines, None = a bar when stderr is a terminal.
    ``quiet``: neither."""

    def __init__(self, total: int, already: int, *, bar: bool | None = None, quiet: bool = False) -> None:
        self.total, self.done, self.failed = total, already, 0
        self.todo = total - already
        self.start = time.perf_counter()
        self.quiet = quiet
        self.bar = (not quiet) and (sys.stderr.isatty() if bar is None else bar)
        self._tqdm = None
        if self.bar:
            try:
                from tqdm import tqdm
            except ImportError:
                pass
            else:
                self._tqdm = tqdm(total=total, initial=already, unit="task", dynamic_ncols=True, file=sys.stderr)
        self._beat = self.start
        if already:
            log.info("%d of %d tasks already in the store; %d to run", already, total, self.todo)
        elif quiet and self.todo:
            log.info("running %d task(s)", self.todo)
        self._draw()

    def log(self, level: int, message: str, *args: object) -> None:
        """Log a line without breaking the live bar."""
        if self._tqdm is not None:
            from tqdm import tqdm

            with tqdm.external_write_mode(file=sys.stderr):
                log.log(level, message, *args)
        elif self.bar:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()
            log.log(level, message, *args)
            self._draw()
        else:
            log.log(level, message, *args)

    def update(self, record: TaskRecord) -> None:
        self.done += 1
        self.failed += not record.success
        if self._tqdm is not None:
            self._tqdm.update(1)
            self._tqdm.set_postfix(failed=self.failed, refresh=False)
        elif self.bar:
            self._draw()
        elif self.quiet:
            now = time.perf_counter()
            if now - self._beat >= HEARTBEAT_S and self.done < self.total:
                self._beat = now
                log.info("%d/%d tasks done, %d failed, %s left", self.done, self.total, self.failed,
                         _clock(self.eta()))
        else:
            outcome = (f"objective {record.objective:.6g}, {record.iterations} iterations" if record.success
                       else f"{record.status}: {record.solver_status or (record.error.splitlines() or [''])[-1]}")
            log.info("[%d/%d] %s: %s (%.2f s; %d failed, %s left)", self.done, self.total, record.label, outcome,
                     record.wall_s, self.failed, _clock(self.eta()))

    def eta(self) -> float:
        ran = self.done - (self.total - self.todo)
        left = self.total - self.done
        return (time.perf_counter() - self.start) / ran * left if ran else float("nan")

    def _draw(self) -> None:
        if not self.bar or self._tqdm is not None:
            return
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} done, "
                         f"{self.failed} failed, {self.total - self.done} remaining, ETA {_clock(self.eta())}  ")
        sys.stderr.flush()

    def close(self) -> None:
        if self._tqdm is not None:
            self._tqdm.close()
        elif self.bar:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _clock(seconds: float) -> str:
    if seconds != seconds:  # nan: nothing finished yet
        return "?"
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s" if m else f"{s}s"
