"""An independent transcription with the original PyRoboCOP's NLP layout (docs/reference/nlp-layout.md), for tests.

Variables per element: x_{t,0} and, at each collocation point, x, xdot, y, u; rows: DAE, derivative relations
``-xdot_{t,k} + (1/h) sum_j x_{t,j} D[j,k] = 0`` and continuity ``-x_{t+1,0} + x_{t,K} = 0`` (Radau). Written
directly with CasADi, sharing nothing with pyrobocop but the collocation coefficients.
"""

import casadi as ca
import numpy as np

from pyrobocop.protocol.trace import legacy_numpy_mode


def solve_original_layout(problem, scheme, tol=1e-8):
    with legacy_numpy_mode():  # the user classes call numpy on SX, as in pyrobocop's own tracing
        return _solve(problem, scheme, tol)


def _solve(problem, scheme, tol):
    n_d, n_a, n_u, n_p, n_cc, T, times, _, _ = problem.get_info()
    assert n_p == 0 and n_cc == 0 and scheme.shares_end_state and not scheme.explicit
    c = scheme.coefficients
    K = scheme.degree
    times = np.asarray(times, dtype=float)
    n_w = 2 * n_d + n_a + n_u
    w, lbw, ubw, w0, g, lbg, ubg = [], [], [], [], [], [], []
    J = 0

    def var(n, lb, ub, guess):
        v = ca.SX.sym("v", n)
        w.append(v), lbw.append(np.asarray(lb, float)), ubw.append(np.asarray(ub, float))
        w0.append(np.asarray(guess, float))
        return v

    def obj_array(v):
        out = np.empty(v.shape[0], dtype=object)
        for i in range(v.shape[0]):
            out[i] = v[i]
        return out

    x_start = var(n_d, problem.initialcondition(), problem.initialcondition(), problem.initialcondition())
    for t in range(T):
        lb, ub = (np.clip(np.asarray(b, float), -1e20, 1e20) for b in problem.bounds(t))
        guess = np.concatenate([np.asarray(a, float).ravel() if np.size(a) else np.zeros(0)
                                for a in problem.initialpoint(t)])[:n_w]
        h = times[t + 1] - times[t]
        X = [x_start]
        points = []
        for _ in range(K):
            xk = var(n_d, lb[:n_d], ub[:n_d], guess[:n_d])
            xd = var(n_d, lb[n_d:2 * n_d], ub[n_d:2 * n_d], guess[n_d:2 * n_d])
            yk = var(n_a, lb[2 * n_d:2 * n_d + n_a], ub[2 * n_d:2 * n_d + n_a], np.zeros(n_a))
            uk = var(n_u, lb[2 * n_d + n_a:], ub[2 * n_d + n_a:], guess[2 * n_d + n_a:])
            X.append(xk)
            points.append((xk, xd, yk, uk))
        for k, (xk, xd, yk, uk) in enumerate(points):
            tk = times[t] + h * c.tau[k]
            res = np.empty((n_d + n_a, 1), dtype=object)
            res[:] = 0.0
            problem.constraint(res, tk, obj_array(xk), obj_array(xd), obj_array(yk), obj_array(uk), [])
            g.append(ca.vertcat(*[ca.SX(r) for r in res[:, 0]]))
            lbg.append(np.zeros(n_d + n_a)), ubg.append(np.zeros(n_d + n_a))
            J += h * c.w[k] * problem.objective(tk, obj_array(xk), obj_array(xd), obj_array(yk), obj_array(uk), [])
        for k, (_xk, xd, _yk, _uk) in enumerate(points):
            g.append(-xd + sum(X[j] * c.D[j, k] for j in range(K + 1)) / h)
            lbg.append(np.zeros(n_d)), ubg.append(np.zeros(n_d))
        final = t == T - 1
        lbn, ubn = (np.clip(np.asarray(b, float)[:n_d], -1e20, 1e20) for b in problem.bounds(t + 1))
        if final and hasattr(problem, "bounds_finaltime"):
            lbn, ubn = (np.asarray(b, float) for b in problem.bounds_finaltime())
        x_next = var(n_d, lbn if final else -1e20 * np.ones(n_d), ubn if final else 1e20 * np.ones(n_d),
                     guess[:n_d])
        g.append(-x_next + X[K])
        lbg.append(np.zeros(n_d)), ubg.append(np.zeros(n_d))
        x_start = x_next
    solver = ca.nlpsol("original", "ipopt", {"x": ca.vertcat(*w), "f": J, "g": ca.vertcat(*g)},
                       {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "tol": tol}})
    out = solver(x0=np.concatenate(w0), lbx=np.concatenate(lbw), ubx=np.concatenate(ubw),
                 lbg=np.concatenate(lbg), ubg=np.concatenate(ubg))
    return float(out["f"]), solver.stats()["return_status"]
