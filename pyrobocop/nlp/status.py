"""Solver outcomes: an enumeration whose members carry IPOPT's name, a success flag and a message with a hint."""

from __future__ import annotations

from enum import Enum


class Status(Enum):
    """Why a solve ended. ``status.message`` says what happened and what to try."""

    SOLVE_SUCCEEDED = ("Solve_Succeeded", True, "Optimal solution found within the requested tolerances.")
    SOLVED_TO_ACCEPTABLE_LEVEL = ("Solved_To_Acceptable_Level", True,
                                  "Solved to IPOPT's acceptable (looser) tolerances; tighten acceptable_tol if needed.")
    FEASIBLE_POINT_FOUND = ("Feasible_Point_Found", True, "A feasible point was found (square problem).")
    INFEASIBLE_PROBLEM_DETECTED = ("Infeasible_Problem_Detected", False,
                                   "IPOPT converged to a point of local infeasibility: check bounds, the final state "
                                   "and the horizon; see the largest violations in the report.")
    SEARCH_DIRECTION_TOO_SMALL = ("Search_Direction_Becomes_Too_Small", False,
                                  "The search direction became too small; the problem may be badly scaled.")
    DIVERGING_ITERATES = ("Diverging_Iterates", False,
                          "Iterates diverged: bound the variables that run away.")
    USER_REQUESTED_STOP = ("User_Requested_Stop", False, "Stopped by a user callback.")
    STALLED = ("Stalled", False, "A warm homotopy stage was stopped after an iteration far slower than its earlier "
                                 "ones (linear-solver trouble, see StallGuard); the homotopy retried it cold.")
    MAXIMUM_ITERATIONS_EXCEEDED = ("Maximum_Iterations_Exceeded", False,
                                   "The iteration limit was reached; raise max_iter or improve the initial guess.")
    MAXIMUM_CPUTIME_EXCEEDED = ("Maximum_CpuTime_Exceeded", False, "The CPU time limit was reached.")
    MAXIMUM_WALLTIME_EXCEEDED = ("Maximum_WallTime_Exceeded", False, "The wall time limit was reached.")
    RESTORATION_FAILED = ("Restoration_Failed", False,
                          "IPOPT's restoration phase failed: the problem may be infeasible or degenerate near the "
                          "last iterate; try another guess or a complementarity homotopy.")
    ERROR_IN_STEP_COMPUTATION = ("Error_In_Step_Computation", False,
                                 "The linear solver failed to compute a step; the KKT matrix may be singular.")
    NOT_ENOUGH_DEGREES_OF_FREEDOM = ("Not_Enough_Degrees_Of_Freedom", False,
                                     "More equality constraints than free variables: check n_a, n_cc and fixed bounds.")
    INVALID_PROBLEM_DEFINITION = ("Invalid_Problem_Definition", False, "IPOPT rejected the problem definition.")
    INVALID_OPTION = ("Invalid_Option", False, "An IPOPT option name or value is invalid; see IPOPT's message.")
    INVALID_NUMBER_DETECTED = ("Invalid_Number_Detected", False,
                               "A NaN or inf appeared in a function or derivative during the iterations.")
    UNRECOVERABLE_EXCEPTION = ("Unrecoverable_Exception", False, "IPOPT raised an unrecoverable exception.")
    NONIPOPT_EXCEPTION_THROWN = ("NonIpopt_Exception_Thrown", False, "An exception was thrown during evaluation.")
    INSUFFICIENT_MEMORY = ("Insufficient_Memory", False, "IPOPT ran out of memory.")
    INTERNAL_ERROR = ("Internal_Error", False, "IPOPT reported an internal error.")
    COMPLEMENTARITY_VIOLATED = ("Complementarity_Violated", False,
                                "IPOPT converged, but a complementarity product exceeds the tolerance: the relaxed "
                                "solution is not complementary. Use a smaller final delta or the homotopy.")
    REAL_TIME_ITERATION = ("Real_Time_Iteration", False,
                           "One SQP step was taken (a real-time iteration): the point is the step's, not a converged "
                           "optimum. A controller applies it by design; solve with IPOPT or FATROP for an optimum.")
    QP_FAILED = ("QP_Failed", False,
                 "The QP of the SQP step was not solved (its solver failed or stopped at its iteration limit); the "
                 "point returned is the step's start.")
    LINE_SEARCH_FAILED = ("Line_Search_Failed", False,
                          "The line search found no acceptable step; try another guess or IPOPT.")
    NOT_FEASIBLE = ("Not_Feasible", False,
                    "The solver reported convergence, but the point violates the NLP's rows or bounds by more than "
                    "1e-5 (checked on the original NLP); solve with IPOPT.")
    INTERRUPTED = ("Interrupted", False, "Stopped by Ctrl-C (SIGINT): solve raised SolveInterrupted, whose .solution "
                                         "holds the last iterate.")
    UNKNOWN = ("Unknown", False, "The solver ended with a status pyrobocop does not know.")

    def __init__(self, ipopt_name: str, success: bool, message: str) -> None:
        self.ipopt_name = ipopt_name
        self.success = success
        self.message = message

    def __str__(self) -> str:
        return f"{self.name}: {self.message}"

    @classmethod
    def from_ipopt(cls, return_status: str) -> Status:
        """The member for IPOPT's ``return_status`` string (``UNKNOWN`` for anything else)."""
        return _BY_IPOPT_NAME.get(return_status, cls.UNKNOWN)


_BY_IPOPT_NAME = {member.ipopt_name: member for member in Status}
