"""Exceptions raised by pyrobocop. Messages name the method, the element, what was expected and what came back."""


class PyRoboCOPError(Exception):
    """Base class of every pyrobocop error."""


class ProblemDefinitionError(PyRoboCOPError, ValueError):
    """The user's problem class returned something that violates the protocol."""


class IncompatibleOptionsError(PyRoboCOPError, ValueError):
    """Options passed to ``solve`` that cannot be combined with this problem."""


class SolveFailed(PyRoboCOPError, RuntimeError):
    """Raised by ``Solution.raise_for_status``; carries the failed ``solution`` (its last iterate)."""

    def __init__(self, solution) -> None:
        self.solution = solution
        super().__init__(f"{solution.status.name}: {solution.status.message}")


class SolveInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) during IPOPT: raised once IPOPT has stopped, so scripts, studies and the CLI stop too.

    ``solution``: the ``Solution`` at the last iterate (status ``INTERRUPTED``; objective and violations evaluated
    there; a ``LeanSolution`` from ``CompiledProblem.resolve``), or None when the interrupt is caught below
    ``solve``. ``result``: the stopped IPOPT run. Pickled (a worker process sending it back), a ``LeanSolution``
    travels as the full ``Solution`` it stands for: it holds the compiled NLP and its solvers, which do not pickle.
    """

    def __init__(self, result, solution=None) -> None:
        self.result = result
        self.solution = solution
        super().__init__(f"interrupted (Ctrl-C) after {result.iterations} IPOPT iterations; "
                         "the last iterate is in .solution")

    def __reduce__(self):  # picklable, so that worker processes of an enumeration or a batch can send it back
        solution = self.solution
        if solution is not None and hasattr(type(solution), "to_solution"):  # a LeanSolution
            solution = solution.to_solution()
        return type(self), (self.result, solution)


class ClosedLoopInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) during ``run_closed_loop``: raised once the controller or the plant has stopped.

    ``loop``: the ``ClosedLoop`` of the steps finished before the interrupt (its ``times`` and ``states`` one
    longer than its ``steps``); ``step``: the index of the step that was interrupted; ``interrupted``: the
    original ``KeyboardInterrupt`` (a ``SolveInterrupted`` with the controller's last iterate when it came during a
    solve), also the ``__cause__``."""

    def __init__(self, loop, step: int, interrupted: BaseException | None = None) -> None:
        self.loop, self.step, self.interrupted = loop, step, interrupted
        super().__init__(f"closed loop interrupted (Ctrl-C) in step {step}; the {len(loop.steps)} finished "
                         "step(s) are in .loop")


class SolutionFileError(PyRoboCOPError, ValueError):
    """A file that is not a readable pyrobocop solution (truncated, corrupted, crafted, or another format)."""


class OutputPathError(PyRoboCOPError, OSError):
    """An output location pyrobocop refuses or fails to write (an existing file, a symbolic link, no permission)."""


class StaleCompiledProblem(ProblemDefinitionError):
    """A ``CompiledProblem`` was used after its problem object changed what the compiled NLP baked in."""
