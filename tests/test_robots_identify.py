"""Payload identification of the 7-joint arm (examples/arm_payload.py) on a coarse grid: the data come from an
adaptive Runge-Kutta simulation of the true closed loop, so the noise-free estimate carries only the transcription's
error, and noise moves it by about its standard error."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop.estimation import estimate
from pyrobocop.examples.arm_payload import ELEMENT, SAMPLE_DT, TRUE_MASS, make_problem, run_estimation


def test_noise_free_data_give_the_true_mass():
    problem = make_problem(T=25, noise_std=0.0)
    result = estimate(problem, pyrobocop.Radau(3), ipopt_options={"tol": 1e-12})
    assert result.solution.success
    assert abs(result.estimate[0] - TRUE_MASS) / TRUE_MASS < 5e-4
    # the fitted angles follow the simulation's true ones at the element ends (every 4th sample)
    every = int(round(ELEMENT / SAMPLE_DT))
    np.testing.assert_allclose(result.solution.x[:, :7], problem.experiment.states[::every, :7], atol=2e-4)


@pytest.mark.slow
def test_noisy_data_the_registry_run():
    solution = run_estimation(T=25, noise_std=1e-3, seed=1)
    assert solution.success
    assert solution.report["relative error |m̂ − m|/m"] < 0.03
    assert solution.names["p"] == ("payload mass",) or list(solution.names["p"]) == ["payload mass"]


def test_the_controller_must_stay_within_the_effort_limits():
    from pyrobocop.examples.arm_payload import CENTRE, PAYLOAD
    from pyrobocop.robots.arm import ArmTask, bundled_urdf
    from pyrobocop.robots.identify import PayloadArm, Tracking, simulate_experiment
    from pyrobocop.robots.urdf import load_urdf

    arm = PayloadArm(load_urdf(bundled_urdf()), ArmTask(q0=CENTRE, horizon=0.02, T=1), PAYLOAD,
                     Tracking(CENTRE, kp=1e5))
    with pytest.raises(ValueError, match="beyond its effort limit"):
        simulate_experiment(arm, 30.0)
