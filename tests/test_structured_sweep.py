"""Large elements take their Jacobian and Hessian from one forward sweep (``nlp/structured.py``, ``ONE_SWEEP``)
where their points are not recorded tapes (those take the tape's derivatives, ``tests/test_hessian.py``): the same
derivatives as the separate Jacobian and Hessian of the element, and as CasADi's of the expanded graph."""

import casadi as ca
import numpy as np

from pyrobocop import Radau
from pyrobocop._solve import build
from pyrobocop.examples.elementwise_gp import ElementwiseGPMasses
from pyrobocop.nlp import structured as st

from .test_structured import assert_structured_matches_expanded


def _gp_nlp():
    # 500 training points: ~24,500 instructions per element, above ONE_SWEEP
    return build(ElementwiseGPMasses(n_train=500, T=3), Radau(1)).nlp


def test_large_element_matches_the_expanded_derivatives():
    nlp = _gp_nlp()
    em = nlp.transcription.element_maps[0]
    assert em.rows.n_instructions() + em.cost.n_instructions() > st.ONE_SWEEP
    assert_structured_matches_expanded(nlp)


def test_one_sweep_equals_the_separate_jacobian_and_hessian():
    em = _gp_nlp().transcription.element_maps[0]
    v, th = em.rows.sx_in(0), em.rows.sx_in(1)
    r, c = em.rows(v, th), em.cost(v, th)
    lam, sigma = ca.SX.sym("lam", r.shape[0]), ca.SX.sym("sigma")
    fns = {}
    for one_sweep in (False, True):
        J, H = st.element_derivatives(r, c, v, lam, sigma, one_sweep)
        fns[one_sweep] = ca.Function("d", [v, th, sigma, lam], [J, H])
    J0, H0 = fns[False].sparsity_out(0), fns[False].sparsity_out(1)
    assert fns[True].sparsity_out(0) == J0 and fns[True].sparsity_out(1) == H0
    assert H0.is_triu() and H0.nnz() >= 45  # the model's 9 inputs couple densely through the kernel
    rng = np.random.default_rng(5)
    for k in range(4):
        args = (rng.uniform(-1, 1, v.shape[0]), em.theta[:, k % em.theta.shape[1]], rng.standard_normal(),
                rng.standard_normal(r.shape[0]))
        (Ja, Ha), (Jb, Hb) = (fns[s](*args) for s in (False, True))
        assert float(ca.norm_inf(Ha)) > 1e-3  # a Hessian that is not zero
        np.testing.assert_allclose(np.asarray(Jb.nonzeros()), np.asarray(Ja.nonzeros()), rtol=0, atol=1e-10)
        np.testing.assert_allclose(np.asarray(Hb.nonzeros()), np.asarray(Ha.nonzeros()), rtol=0, atol=1e-10)


def test_small_elements_keep_the_separate_derivatives(monkeypatch):
    """Below ONE_SWEEP the path is unchanged; forcing one sweep on a small element gives the same assembly."""
    from .toys import DoubleIntegratorLQR

    nlp = build(DoubleIntegratorLQR(T=5), Radau(3)).nlp
    em = nlp.transcription.element_maps[0]
    assert em.rows.n_instructions() + em.cost.n_instructions() <= st.ONE_SWEEP
    monkeypatch.setattr(st, "ONE_SWEEP", -1)
    assert_structured_matches_expanded(nlp)
