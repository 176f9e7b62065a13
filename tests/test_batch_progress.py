"""What a study prints: a quiet study says it started and beats while it runs; a line logged while the live bar is
drawn never shares the bar's line."""

from __future__ import annotations

import io
import logging
import sys

import pytest

from pyrobocop.batch import progress as progress_module
from pyrobocop.batch.progress import Progress
from pyrobocop.batch.store import TaskRecord


def _record(success: bool = True) -> TaskRecord:
    return TaskRecord(key="k", label="task", inputs={}, status="solved" if success else "failed",
                      objective=1.0, iterations=3, wall_s=0.1, error="", solver_status="")


def test_a_quiet_study_starts_and_beats(caplog, monkeypatch):
    monkeypatch.setattr(progress_module, "HEARTBEAT_S", 0.0)
    with caplog.at_level(logging.INFO, logger="pyrobocop.batch"):
        bar = Progress(3, 0, quiet=True)
        bar.update(_record())
        bar.update(_record(False))
        bar.update(_record())
        bar.close()
    lines = [r.getMessage() for r in caplog.records]
    assert lines[0] == "running 3 task(s)"
    assert lines[1:] == ["1/3 tasks done, 0 failed, 0s left", "2/3 tasks done, 1 failed, 0s left"]


def test_a_line_logged_under_the_bar_clears_it_first(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    monkeypatch.setitem(sys.modules, "tqdm", None)  # the package's own bar
    logger = logging.getLogger("pyrobocop.batch")
    handler = logging.StreamHandler(stream)
    logger.addHandler(handler)
    try:
        bar = Progress(2, 0, bar=True)
        bar.log(logging.WARNING, "task 1: a warning")
        bar.close()
    finally:
        logger.removeHandler(handler)
    text = stream.getvalue()
    before, _, after = text.partition("task 1: a warning\n")
    assert before.endswith("\r\033[K"), repr(text)  # the bar's line was cleared before the record
    assert after.startswith("\r[") and "0/2 done" in after  # and the bar drawn again on its own line


if __name__ == "__main__":  # pragma: no cover
    pytest.main([__file__])
