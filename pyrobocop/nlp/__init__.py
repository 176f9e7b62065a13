"""The NLP and the solvers that run it: ``NLP`` (``min f(z; q)`` s.t. bounded rows and variables), IPOPT
(``Ipopt`` options, ``IpoptSolver``), FATROP on the stage-wise form (``Fatrop``), one SQP step per solve (``RTI``),
and the solve's ``Status``."""

from .fatrop import Fatrop
from .ipopt import Ipopt, IpoptResult, IpoptSolver, SolveInputs
from .problem import NLP, build_nlp
from .rti import RTI
from .solver import Solver, SolverChoice, SolveResult, check_solver
from .status import Status

__all__ = ["NLP", "RTI", "Fatrop", "Ipopt", "IpoptResult", "IpoptSolver", "SolveInputs", "SolveResult", "Solver",
           "SolverChoice", "Status", "build_nlp", "check_solver"]
