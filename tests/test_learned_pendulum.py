"""The GP-model swing-up: the GP fits the simulated plant, its optimum agrees with the true model's, and every build
path gives the same optimum."""

import numpy as np
import pytest

import pyrobocop
from pyrobocop import Tracing
from pyrobocop.examples import gaussian_process as gp
from pyrobocop.examples import learned_pendulum as lp

TIGHT = {"ipopt_options": {"tol": 1e-10}}


@pytest.fixture(scope="module")
def model_1000():
    return gp.fit(*lp.training_data(1000), lp.HYPERPARAMETERS)


def test_gp_predicts_the_plant_on_fresh_states(model_1000):
    Z, y = lp.training_data(2000, noise=0.0, seed=1)
    error = model_1000.mean_numeric(Z) - y
    assert np.sqrt(np.mean(error**2)) < 0.1  # ω̇ spans ±16 rad/s²; the training noise std is 0.02 (measured 0.054)
    z = Z[7]
    assert model_1000.mean(z) == pytest.approx(model_1000.mean_numeric(Z[7:8])[0], rel=1e-8)


def test_simulation_follows_the_plant_equations():
    xs = lp.PLANT.simulate(np.array([[0.3, -1.0]]), np.full((200, 1), 1.5), 0.005)
    theta, omega = xs[:, 0, 0], xs[:, 0, 1]
    # central differences of the RK4 trajectory satisfy the ODE to the differencing error
    np.testing.assert_allclose(np.gradient(theta, 0.005)[1:-1], omega[1:-1], atol=1e-3)
    accel = lp.PLANT.acceleration(theta, omega, 1.5)
    np.testing.assert_allclose(np.gradient(omega, 0.005)[1:-1], accel[1:-1], atol=2e-3)


def test_learned_optimum_agrees_with_the_true_model(model_1000):
    true = pyrobocop.solve(lp.PendulumFrictionSwingUp(T=40))
    learned = pyrobocop.solve(lp.LearnedPendulumSwingUp(T=40, model=model_1000))
    assert true.success and learned.success
    # stated tolerance (GP of 1,000 samples; measured 0.9 %, 0.035 rad, 0.13 N m): 2 % of the effort, 0.1 rad on
    # the path, 0.3 N m RMS on the torque (|u| <= 5; the bang-bang switches move by a fraction of an element)
    assert learned.objective == pytest.approx(true.objective, rel=2e-2)
    assert np.max(np.abs(learned.x[:, 0] - true.x[:, 0])) < 0.1
    assert np.sqrt(np.mean((learned.u - true.u) ** 2)) < 0.3
    assert true.x[:, 0].min() < -0.5  # the optimum swings back once before going up


@pytest.mark.parametrize("tracing", [Tracing(inline_limit=0, map_threads=2), Tracing(symbolic_time=False),
                                     Tracing(symbolic_time=False, grouping=False)],
                         ids=["call", "grouped", "per-point"])
def test_every_build_path_gives_the_same_learned_optimum(tracing):
    model = gp.fit(*lp.training_data(200), lp.HYPERPARAMETERS)
    problem = lp.LearnedPendulumSwingUp(T=40, model=model)
    ref = pyrobocop.solve(problem, tracing=Tracing(inline_limit=10**9), **TIGHT)
    sol = pyrobocop.solve(problem, tracing=tracing, **TIGHT)
    assert ref.stats.build_path == "symbolic-time"
    assert sol.stats.build_path.split(" ")[0] == {"call": "symbolic-time", "grouped": "grouped",
                                                    "per-point": "per-point"}[tracing_id(tracing)]
    assert ref.success and sol.success
    assert sol.objective == pytest.approx(ref.objective, rel=1e-8)
    np.testing.assert_allclose(sol.x, ref.x, atol=1e-8)
    np.testing.assert_allclose(sol.u, ref.u, atol=1e-7)


def tracing_id(tracing):
    if not tracing.symbolic_time:
        return "grouped" if tracing.grouping else "per-point"
    return "call"
