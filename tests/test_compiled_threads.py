"""One compiled problem shared by threads: every solve returns its own answer (the same as that input's solve in
one thread), never another thread's, and the process survives."""

from __future__ import annotations

import threading

import numpy as np

import pyrobocop as P
from tests.toys import Cart

TIGHT = {"tol": 1e-10}


def test_threads_sharing_a_compiled_problem_each_get_their_own_answer():
    compiled = P.compile(Cart(T=20), parameters={"m": 2.0}, references={"ref": 0.0}, ipopt_options=TIGHT)
    inputs = [({"x0": [0.1 * i, -0.05 * i], "parameters": {"m": 1.0 + 0.25 * i},
                "references": {"ref": 0.2 * np.sin(i + compiled.collocation_times)}}) for i in range(8)]
    sequential = [compiled.solve(**kw) for kw in inputs]
    assert all(s.success for s in sequential)
    results: dict[tuple[int, int], tuple] = {}
    errors: list[BaseException] = []
    start = threading.Barrier(4)

    def work(worker: int) -> None:
        try:
            start.wait()
            for round_ in range(3):
                for i in range(worker, len(inputs), 4) if round_ % 2 == 0 else range(len(inputs)):
                    lean = compiled.resolve(**inputs[i])
                    shifted = compiled.shift(lean)  # shares the shift maps
                    full = compiled.solve(**inputs[i])
                    results[(worker, round_ * 100 + i)] = (i, lean.objective, lean.z, lean.u, full.objective,
                                                           full.z, shifted.z)
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(w,)) for w in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert len(results) == 4 * (2 + 8 + 2)
    for i, lean_objective, lean_z, lean_u, objective, z, _ in results.values():
        want = sequential[i]
        assert lean_objective == objective == want.objective
        np.testing.assert_array_equal(lean_z, want.z)
        np.testing.assert_array_equal(z, want.z)
        np.testing.assert_array_equal(lean_u, want.u)
