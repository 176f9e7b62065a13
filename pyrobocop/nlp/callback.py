"""IPOPT's iteration callback as CasADi wants it (``nlpsol`` option ``iteration_callback``): one base class for the
signature, so that a callback only says what it does after an iteration."""

from __future__ import annotations

from typing import Any

import casadi as ca


class IterationCallback(ca.Callback):
    """Called by IPOPT after every iteration with the ``nlpsol`` outputs (x, f, g, lam_x, lam_g, lam_p) of the
    current iterate. A subclass implements ``after_iteration``; returning True asks IPOPT to stop
    (``User_Requested_Stop``)."""

    def __init__(self, name: str, nx: int, ng: int, npar: int) -> None:
        ca.Callback.__init__(self)
        self.sizes = {"x": nx, "f": 1, "g": ng, "lam_x": nx, "lam_g": ng, "lam_p": npar}
        self.construct(name, {})

    def after_iteration(self) -> bool:
        raise NotImplementedError

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.sizes[ca.nlpsol_out(i)], 1)

    def eval(self, arg: Any) -> list[ca.DM]:
        return [ca.DM(1 if self.after_iteration() else 0)]
