"""The per-element derivative assembly handed to IPOPT equals CasADi's derivatives of the expanded graph."""

import casadi as ca
import numpy as np
import pytest

from pyrobocop import ControlGrid, Legendre, Radau, Tracing
from pyrobocop.nlp.problem import build_nlp
from pyrobocop.nlp.structured import structured
from pyrobocop.protocol.adapter import read_problem
from pyrobocop.transcription.assemble import transcribe
from pyrobocop.transcription.blocks import RowBlock

from .test_language import Affine, Climb, Track, Via
from .test_transcription import Tiny
from .toys import DoubleIntegratorLQR, MinTimeDoubleIntegrator


class BoundedXdot(DoubleIntegratorLQR):
    def bounds(self, t):  # finite xdot bounds on one component only: exercises the dropped rows
        return np.array([-9, -9, -np.inf, -0.3, -9.0]), np.array([9, 9, np.inf, 0.3, 9.0])


def _extra_block(tr):
    """A nonlinear row over several elements and the parameters, as a reformulation would add."""
    z, n = tr.z, tr.z.shape[0]
    expr = ca.vertcat(z[1] * z[n // 2] - z[n - 1] ** 2, ca.sin(z[2]) * z[n - 2])
    return RowBlock("extra", expr, np.full(2, -np.inf), np.zeros(2), np.zeros(2, int), np.zeros(2, int),
                    np.arange(2), lambda i: f"row {i}")


def assert_structured_matches_expanded(nlp):
    """The structured f, g, Jacobian and Hessian equal CasADi's derivatives of the expanded graph at a random point."""
    fast = structured(nlp)
    assert fast is not None
    rng = np.random.default_rng(3)
    z = rng.uniform(-1, 1, nlp.z.shape[0])
    lam = rng.standard_normal(nlp.g.shape[0])
    sigma = 0.7
    lam_sym = ca.SX.sym("lam", nlp.g.shape[0])
    s_sym = ca.SX.sym("s")
    ref = ca.Function("ref", [nlp.z, nlp.q, s_sym, lam_sym], [
        nlp.f, ca.gradient(nlp.f, nlp.z), nlp.g, ca.jacobian(nlp.g, nlp.z),
        ca.triu(ca.hessian(s_sym * nlp.f + ca.dot(lam_sym, nlp.g), nlp.z)[0])])
    f, _, g, J, H = (np.asarray(ca.densify(v)) for v in ref(z, nlp.q_value, sigma, lam))
    o = fast.options
    g2, J2 = o["jac_g"](z, nlp.q_value)
    H2 = o["hess_lag"](z, nlp.q_value, sigma, lam)
    oracle = ca.Function("oracle", [fast.problem["x"], fast.problem["p"]], [fast.problem["f"], fast.problem["g"]])
    f3, g3 = oracle(z, nlp.q_value)
    np.testing.assert_allclose(float(f3), f.item(), rtol=1e-12)
    np.testing.assert_allclose(np.asarray(g2).ravel(), g.ravel(), atol=1e-12)
    np.testing.assert_allclose(np.asarray(g3).ravel(), g.ravel(), atol=1e-12)
    np.testing.assert_allclose(np.asarray(ca.densify(J2)), J, atol=1e-11)
    np.testing.assert_allclose(np.asarray(ca.densify(H2)), H, atol=1e-10)
    assert H2.sparsity().is_triu()


@pytest.mark.parametrize("problem, scheme", [
    (DoubleIntegratorLQR(T=5), Radau(3)),
    (BoundedXdot(T=6), Radau(2)),
    (MinTimeDoubleIntegrator(T=5), Legendre(2)),
    (Tiny(), Radau(1)),
    (MinTimeDoubleIntegrator(T=4), Radau(1)),
    (Climb(time_cap=True), Radau(3)),  # path constraints
    (Affine(), Legendre(2)),  # boundary conditions, free x(t0)
    (Via(), Radau(2)),  # point constraints
    (Track(ControlGrid(piecewise_constant=[0], elements_per_interval=3), np.sin), Radau(2)),
    (Track(ControlGrid(rate_continuous=[0]), np.cos), Radau(3)),
], ids=lambda v: type(v).__name__ if not isinstance(v, Radau | Legendre) else repr(v))
@pytest.mark.parametrize("extra", [False, True])
def test_structured_derivatives_equal_the_expanded_ones(problem, scheme, extra):
    tr = transcribe(read_problem(problem), scheme)
    blocks = (_extra_block(tr),) if extra else ()
    nlp = build_nlp(tr, blocks=blocks, objective=ca.sum1(tr.z[:4] ** 3) if extra else 0.0)
    assert_structured_matches_expanded(nlp)


def test_per_point_traces_have_no_element_map():
    from .test_transcription import Switching

    tr = transcribe(read_problem(Switching()), Radau(1), Tracing(grouping=False))
    assert tr.element_maps == () and structured(build_nlp(tr)) is None
