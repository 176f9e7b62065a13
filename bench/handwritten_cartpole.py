"""The cart-pole swing-up NLP of docs/examples/core.md, written by hand with CasADi SX and ``nlpsol('ipopt')``.

This is the baseline pyrobocop is measured against: what an expert writes directly in CasADi for the same
discretisation, with nothing generic in it (no protocol, no tracing of user methods, no row bookkeeping).

Discretisation (identical to ``pyrobocop.solve(CartPoleSwingUp(T), Radau(3))``):

* Radau IIA collocation, K = 3, nodes / derivative matrix / weights from ``pyrobocop.transcription.coefficients``;
  ``xdot_{t,k} = (1/h) sum_j X_{t,j} D[j, k]`` over the augmented nodes ``{0, tau_1..tau_K}``.
* Decision vector ``w = (x_0, W_0, ..., W_{T-1})`` with ``W_t = (x_{t,1}, u_{t,1}, ..., x_{t,K}, u_{t,K})``
  (point-major: state and control of each collocation point together). xdot is not a variable, and the last
  collocation state ``x_{t,K}`` is the next element's start state (no duplicated states, no continuity rows).
  This is the same set of variables as pyrobocop's ``Layout``, ordered differently.
* Rows per element ``g_t = (r_{t,1..K}, xdot_{t,1..K})``: the dynamics residuals ``f(x, u) - xdot`` (4 per point)
  and the xdot bounds as inequality rows ``[-10, 10]^2 x [-100, 100]^2`` (4 per point).
* Objective ``sum_t h sum_k w_k L(x_{t,k}, u_{t,k})``. Bounds: states at the points as in docs/examples/core.md,
  controls in ``[-20, 20]``; ``x_0 = (3, 0, 0, 0)`` and ``x_{T-1,K} = (0.5, pi, 0, 0)`` pinned through equal bounds.
* Initial guess ``x = (3, 0, 0, 0)``, ``u = 5`` everywhere.

One symbolic element function is ``map``-ped over the T elements and expanded into a single SX graph.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from pyrobocop.transcription.coefficients import coefficients_for, radau_iia_nodes

N_X, N_U, K = 4, 1, 3
HORIZON = 3.3
MC, MP, L, G = 1.0, 1.0, 0.75, 9.8
X_START = np.array([3.0, 0.0, 0.0, 0.0])
X_GOAL = np.array([0.5, np.pi, 0.0, 0.0])
X_LB = np.array([-5.0, -2 * np.pi, -10.0, -10.0])
X_UB = -X_LB
XDOT_LB = np.array([-10.0, -10.0, -100.0, -100.0])
XDOT_UB = -XDOT_LB
U_LB, U_UB = np.array([-20.0]), np.array([20.0])
U_GUESS = np.array([5.0])


@dataclass
class HandwrittenNLP:
    T: int
    solver: ca.Function
    args: dict
    build_s: float
    n_x: int
    n_g: int


def _dynamics() -> ca.Function:
    x, u = ca.SX.sym("x", N_X), ca.SX.sym("u", N_U)
    th, dx, dth = x[1], x[2], x[3]
    s, c = ca.sin(th), ca.cos(th)
    den = MC + MP * s**2
    xdd = (u + MP * s * (L * dth**2 + G * c)) / den
    thdd = (-u * c - MP * L * dth**2 * c * s - (MC + MP) * G * s) / (L * den)
    lag = (th - np.pi) ** 2 + 0.1 * dx**2 + 0.1 * dth**2 + 0.1 * (x[0] - 0.5) ** 2 + 0.01 * u**2
    return ca.Function("f", [x, u], [ca.vertcat(dx, dth, xdd, thdd), lag])


def _element(h: float) -> ca.Function:
    """(x_start, W_t) -> (g_t, cost_t) for one element of width h."""
    coef = coefficients_for(radau_iia_nodes(K))
    f = _dynamics()
    b0 = ca.SX.sym("b0", N_X)
    W = ca.SX.sym("W", (N_X + N_U) * K)
    P = ca.reshape(W, N_X + N_U, K)  # one column per collocation point: (x; u)
    X, U = P[:N_X, :], P[N_X:, :]
    Xdot = ca.mtimes(ca.horzcat(b0, X), ca.DM(coef.D)) / h
    res, cost = [], 0
    for k in range(K):
        fk, lk = f(X[:, k], U[:, k])
        res.append(fk - Xdot[:, k])
        cost += float(coef.w[k]) * lk
    g = ca.vertcat(*res, ca.vec(Xdot))
    return ca.Function("element", [b0, W], [g, h * cost])


def build(T: int = 100, ipopt_options: dict | None = None) -> HandwrittenNLP:
    """The NLP and its IPOPT solver for T elements of width 3.3 / T."""
    start = time.perf_counter()
    h = HORIZON / T
    n_w = (N_X + N_U) * K
    w = ca.SX.sym("w", N_X + T * n_w)
    Wm = ca.reshape(w[N_X:], n_w, T)
    x_end = Wm[n_w - N_X - N_U: n_w - N_U, :]  # x_{t,K}
    B = ca.horzcat(w[:N_X], x_end[:, : T - 1])  # start state of every element
    Gm, C = _element(h).map(T)(B, Wm)
    nlp = {"x": w, "f": ca.sum2(C), "g": ca.vec(Gm)}

    point_lb, point_ub = np.concatenate([X_LB, U_LB]), np.concatenate([X_UB, U_UB])
    lbx = np.concatenate([X_START, np.tile(point_lb, K * T)])
    ubx = np.concatenate([X_START, np.tile(point_ub, K * T)])
    last = slice(lbx.size - N_X - N_U, lbx.size - N_U)
    lbx[last], ubx[last] = X_GOAL, X_GOAL
    x0 = np.concatenate([X_START, np.tile(np.concatenate([X_START, U_GUESS]), K * T)])
    lbg = np.tile(np.concatenate([np.zeros(N_X * K), np.tile(XDOT_LB, K)]), T)
    ubg = np.tile(np.concatenate([np.zeros(N_X * K), np.tile(XDOT_UB, K)]), T)

    options = {"tol": 1e-6, "print_level": 0, "sb": "yes", **(ipopt_options or {})}
    solver = ca.nlpsol("handwritten", "ipopt", nlp, {"ipopt": options, "print_time": False, "error_on_fail": False})
    build_s = time.perf_counter() - start
    args = {"x0": x0, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
    return HandwrittenNLP(T=T, solver=solver, args=args, build_s=build_s, n_x=w.shape[0], n_g=lbg.size)


_EVAL_KEYS = ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


def solve(T: int = 100, ipopt_options: dict | None = None) -> dict:
    """Build and solve; timings as pyrobocop reports them (IPOPT internal = solver-call wall time - evaluations)."""
    nlp = build(T, ipopt_options)
    start, cpu = time.perf_counter(), time.process_time()
    out = nlp.solver(**nlp.args)
    solve_s, solve_cpu = time.perf_counter() - start, time.process_time() - cpu
    stats = nlp.solver.stats()
    eval_s = sum(float(stats.get(f"t_wall_{k}", 0.0)) for k in _EVAL_KEYS)
    total = float(stats.get("t_wall_total", solve_s))
    eval_cpu = sum(float(stats.get(f"t_proc_{k}", 0.0)) for k in _EVAL_KEYS)
    w = np.asarray(out["x"]).ravel()
    pts = w[N_X:].reshape(T, K, N_X + N_U)
    return {
        "success": bool(stats.get("success", False)),
        "return_status": str(stats.get("return_status", "")),
        "objective": float(out["f"]),
        "iterations": int(stats.get("iter_count", 0)),
        "build_s": nlp.build_s,
        "solve_s": solve_s,
        "internal_s": max(total - eval_s, 0.0),
        "eval_s": eval_s,
        "solve_cpu_s": solve_cpu,
        "eval_cpu_s": eval_cpu,
        "n_variables": nlp.n_x,
        "n_constraints": nlp.n_g,
        "x": np.vstack([w[:N_X], pts[:, -1, :N_X]]),  # (T+1, 4) states at element boundaries
        "u": pts[:, :, N_X:],  # (T, K, 1)
    }


if __name__ == "__main__":
    import sys

    r = solve(int(sys.argv[1]) if len(sys.argv) > 1 else 100)
    print({k: v for k, v in r.items() if k not in ("x", "u")})
