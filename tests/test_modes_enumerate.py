"""Mode enumeration: every sequence reported (infeasible ones with their status), ranking, parallel workers."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop import Mode, Status, enumerate_mode_sequences
from pyrobocop.examples.mode_sequence import enumerate_faces
from pyrobocop.modes.enumerate import mode_sequences


def along_x0(x, y, u):
    return [u[0], 0.0]


def along_x1(x, y, u):
    return [0.0, 2.0 * u[0]]


MODES = (Mode(name="A", n_d=2, n_u=1, dynamics=along_x0, u_bounds=(-1.0, 1.0)),
         Mode(name="B", n_d=2, n_u=1, dynamics=along_x1, u_bounds=(-1.0, 1.0)))
OPTIONS = {"initial_state": [0.0, 0.0], "final_state": [1.0, 1.0], "elements": 5}


def test_sequence_counts():
    assert len(mode_sequences(4, 2)) == 4 + 16
    assert len(mode_sequences(4, 2, min_length=2)) == 16
    assert len(mode_sequences(4, 2, repeats=False)) == 4 + 12
    assert mode_sequences(2, 2)[:3] == [(0,), (1,), (0, 0)]


@pytest.mark.parametrize("workers", [1, 2])
def test_infeasible_sequences_are_reported_not_dropped(workers):
    result = enumerate_mode_sequences(MODES, 2, workers=workers, **OPTIONS)
    assert len(result) == 6 and result.workers == workers
    assert [r.sequence for r in result.solved] in ([("A", "B"), ("B", "A")], [("B", "A"), ("A", "B")])
    for r in result.solved:
        assert r.objective == pytest.approx(1.5, abs=1e-5)
    # A alone, B alone, A→A, B→B cannot move both coordinates
    assert {r.sequence for r in result.failed} == {("A",), ("B",), ("A", "A"), ("B", "B")}
    assert all(r.status is not Status.SOLVE_SUCCEEDED and not r.success for r in result.failed)
    assert result.best.sequence in (("A", "B"), ("B", "A"))
    np.testing.assert_allclose(sorted(result.get("B", "A").durations), [0.5, 1.0], atol=1e-5)
    table = result.table()
    assert "A -> B" in table and "2 of 6 sequences solved" in table
    # columns aligned: every row's status, iterations and durations start under their headers
    header, *rows = table.splitlines()[:-1]
    for r, line in zip(result.results, rows, strict=True):
        assert line[header.index("status"):] == r.status.name
        assert line[header.index("durations"):].startswith(", ".join(f"{d:.4g}" for d in r.durations))
    from pyrobocop.cli.output import format_report

    shown = format_report({"ranking": {"text": "ranking:\n" + table}})
    assert shown[1] == "  ranking:" and [line[2:] for line in shown[2:]] == table.splitlines()  # as written
    assert result.records()[0]["success"] is True


def test_bad_enumeration_input():
    with pytest.raises(ValueError, match="max_length must be an integer >= 1; got 0"):
        enumerate_mode_sequences(MODES, 0, **OPTIONS)
    with pytest.raises(ValueError, match="min_length = 3 exceeds max_length = 2"):
        enumerate_mode_sequences(MODES, 2, min_length=3, **OPTIONS)
    with pytest.raises(ValueError, match="workers must be an integer >= 1; got 0"):
        enumerate_mode_sequences(MODES, 1, workers=0, **OPTIONS)
    wide = Mode(name="wide", n_d=3, n_u=1, dynamics=lambda x, y, u: [u[0], 0.0, 0.0])
    with pytest.raises(pyrobocop.ProblemDefinitionError, match=r"mode 'wide' \(position 1\) has n_d = 3"):
        enumerate_mode_sequences((MODES[0], wide), 2, **OPTIONS)


def test_pushing_faces_coarse_grid():
    # 4 faces, lengths 1 and 2 (4 + 16 sequences), 20 elements per mode, physical face forces.
    result = enumerate_faces(T=20, max_length=2, workers=2)
    assert len(result) == 20
    assert len(result.solved) + len(result.failed) == 20
    best = result.best
    # The problem is symmetric under a quarter turn of the body frame: a sequence and its three rotations have
    # the same optimum. The best class pushes on one face, then on the face a quarter turn clockwise.
    rotations = [("left", "bottom"), ("top", "left"), ("right", "top"), ("bottom", "right")]
    assert best.sequence in rotations
    for seq in rotations:
        assert result.get(*seq).objective == pytest.approx(best.objective, rel=1e-6)
    assert best.total_time < 4.0
    for r in result.solved:
        np.testing.assert_allclose(r.solution.x[-1], [0.0, 0.0, np.pi], atol=1e-6)


def along_x0_with_a_warning(x, y, u):
    import warnings

    warnings.warn("stiff mode", RuntimeWarning, stacklevel=1)
    return [u[0], 0.0]


def test_warnings_from_workers_name_their_sequence(caplog):
    modes = (Mode(name="W", n_d=2, n_u=1, dynamics=along_x0_with_a_warning, u_bounds=(-1.0, 1.0)), MODES[1])
    with caplog.at_level("WARNING", logger="pyrobocop"):
        result = enumerate_mode_sequences(modes, 2, min_length=2, workers=2, **OPTIONS)
    assert len(result) == 4
    warned = {line.split(":")[0] for line in caplog.messages if "RuntimeWarning: stiff mode" in line}
    assert warned == {"sequence W -> W", "sequence W -> B", "sequence B -> W"}  # not B -> B
