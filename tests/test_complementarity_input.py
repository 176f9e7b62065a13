"""Bad complementarity input: every message of ``protocol.adapter._read_pairs`` / ``_check_pair_bounds`` names the
pair and says what was expected."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop import ProblemDefinitionError

from .mpcc_problems import TwoPairs


class Pairs(TwoPairs):
    """TwoPairs with the pair description, the bounds or the sizes replaced."""

    def __init__(self, info=None, lb=None, ub=None, n_cc=2, n_a=4) -> None:
        super().__init__()
        self.info, self.lb, self.ub, self.n_cc, self.n_a = info, lb, ub, n_cc, n_a

    def get_info(self):
        info = list(super().get_info())
        info[1], info[4] = self.n_a, self.n_cc
        return tuple(info)

    def bounds(self, t):
        lb, ub = super().bounds(t)
        if self.lb is not None:
            lb[2:] = self.lb
        if self.ub is not None:
            ub[2:] = self.ub
        return lb, ub

    def get_complementarity_info(self):
        return super().get_complementarity_info() if self.info is None else self.info


def arrays(var1=(0, 2), bnd1=(0, 0), var2=(1, 3), bnd2=(0, 0)):
    return tuple(np.array(a) for a in (var1, bnd1, var2, bnd2))


@pytest.mark.parametrize("problem, message", [
    (Pairs(info=arrays()[:3]),
     r"get_complementarity_info\(\) returned 3 values; expected 4 arrays \(cc_var1, cc_bnd1, cc_var2, cc_bnd2\)"),
    (Pairs(info=arrays(var1=(0,))), r"returned cc_var1 of length 1; expected 2"),
    (Pairs(info=arrays(var2=(1.5, 3))), r"returned non-integer cc_var2 = \[1.5, 3.0\]"),
    (Pairs(info=arrays(var1=(0, 4))),
     r"pair 1 has cc_var1 = 4, outside the algebraic variables 0\.\.3"),
    (Pairs(info=arrays(var2=(-1, 3))), r"pair 0 has cc_var2 = -1, outside the algebraic variables 0\.\.3"),
    (Pairs(info=arrays(bnd1=(0, 2))), r"pair 1 has cc_bnd1 = 2; expected 0 \(lower\) or 1 \(upper\)"),
    (Pairs(info=arrays(bnd2=(-1, 0))), r"pair 0 has cc_bnd2 = -1; expected 0 \(lower\) or 1 \(upper\)"),
    (Pairs(info=arrays(var1=(0, 3), var2=(1, 3))), r"pair 1 pairs y3 with itself"),
    (Pairs(info=arrays(var1=(0, 1), var2=(1, 3))),
     r"y1 appears in more than one pair \(pairs \[0, 1\]\); each algebraic variable may belong to one pair only"),
    (Pairs(lb=[0.0, 0.0, -np.inf, 0.0]),
     r"pair 1 \(y2 ⊥ y3\) measures y2 from its lower bound, which bounds\(0\) gives as -inf; "
     r"a complementarity gap needs a finite bound"),
    (Pairs(info=arrays(bnd2=(1, 0))),
     r"pair 0 \(y0 ⊥ y1\) measures y1 from its upper bound, which bounds\(0\) gives as inf"),
    (Pairs(lb=[0.0, -1e30, 0.0, 0.0]), r"pair 0 \(y0 ⊥ y1\) measures y1 from its lower bound.*-inf"),
    (Pairs(n_cc=3), r"get_info\(\) returned n_cc = 3 pairs but only n_a = 4 algebraic variables"),
])
def test_pair_errors_name_the_pair(problem, message):
    with pytest.raises(ProblemDefinitionError, match=message):
        P.solve(problem)


def test_missing_get_complementarity_info():
    class NoInfo:
        def __init__(self):
            self.inner = TwoPairs()

        def __getattr__(self, name):
            if name == "get_complementarity_info":
                raise AttributeError(name)
            return getattr(self.inner, name)

    problem = NoInfo()
    with pytest.raises(ProblemDefinitionError, match=r"n_cc = 2 complementarity pairs but the class has no "
                                                     r"get_complementarity_info\(\)"):
        P.solve(problem)


def test_column_index_arrays_and_upper_bounds_are_accepted():
    problem = Pairs(info=tuple(a.reshape(-1, 1) for a in arrays()))  # (n_cc, 1) as in original classes
    assert P.solve(problem).success
