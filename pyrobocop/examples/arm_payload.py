"""The payload of the 7-joint arm identified from joint data (docs/examples/arm.md#payload-identification).

A 1.5 kg point mass sits 0.1 m beyond the hand. The arm, driven by a known PD controller whose gravity compensation
ignores the payload, follows cosines of every joint from rest at a known home pose for 2 s; the joint angles are
measured at 200 Hz with noise (std 1e-3 rad). ``pyrobocop.estimation`` fits the payload mass m of the closed-loop
model ``PayloadArm`` (``robots/identify.py``, which says why closed loop) to the angles; the data come from an
adaptive Runge-Kutta simulation, not from the estimator's transcription.

Radau(3) on elements of 0.02 s, the angles sampled at 200 Hz: the misfit reads the samples at the collocation
points by linear interpolation, whose error (h²/8)·q̈ ≈ 7e-5 rad at h = 5 ms stays below the noise (measured with
samples at 50 Hz on the element ends: 0.1 % bias of the noise-free estimate with Radau(2) and (3); Radau(1), which
needs no interpolation there, fitted the angles only to 0.045 rad).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..estimation import EstimationProblem, Measurements, Parameter, estimate
from ..robots.arm import ArmTask, bundled_urdf
from ..robots.dynamics import Payload
from ..robots.identify import PayloadArm, Tracking, simulate_experiment
from ..robots.urdf import load_urdf
from ..transcription.schemes import Radau
from .registry import Example

PAYLOAD = Payload("hand", (0.0, 0.0, 0.1))
TRUE_MASS, GUESS = 1.5, 0.3  #: [kg]
CENTRE = (0.0, 0.4, 0.0, -1.6, 0.0, 1.8, 0.0)  #: the pose the joints swing about [rad]
NAME = "payload mass [kg]"
ELEMENT, SAMPLE_DT = 0.02, 0.005  #: element length and sampling period [s]


def make_problem(T: int = 100, *, noise_std: float = 1e-3, seed: int = 0) -> EstimationProblem:
    """Simulate the experiment (``T`` elements of 0.02 s, samples every ``SAMPLE_DT``) and state the estimation of
    the payload mass."""
    model = load_urdf(bundled_urdf())
    task = ArmTask(q0=CENTRE, horizon=ELEMENT * T, T=T, rest_at_end=False, velocity_bounds=False,
                   position_bounds=False)
    arm = PayloadArm(model, task, PAYLOAD, Tracking(CENTRE), mass_guess=GUESS)
    exp = simulate_experiment(arm, TRUE_MASS, dt=SAMPLE_DT, noise_std=noise_std, seed=seed)
    q_grid = np.array([np.interp(arm.times, exp.times, exp.q[:, i]) for i in range(model.n)]).T
    arm.x_guess = np.hstack([q_grid, np.gradient(q_grid, arm.times, axis=0)])
    measurements = Measurements(exp.times, exp.q, outputs=list(range(model.n)),
                                names=tuple(f"{j} [rad]" for j in model.moving))
    problem = EstimationProblem(arm, measurements, [Parameter(NAME, 0.0, 10.0, GUESS)])
    problem.truth = (TRUE_MASS,)
    problem.experiment = exp
    return problem


def run_estimation(T: int = 100, *, noise_std: float = 1e-3, seed: int = 0, scheme=None, verbose: bool = False):
    """The registry's ``run``: estimate the mass and report it against the truth."""
    problem = make_problem(T, noise_std=noise_std, seed=seed)
    result = estimate(problem, scheme if scheme is not None else Radau(3), verbose=verbose,
                      ipopt_options={"tol": 1e-10})
    report = dict(result.solution.report)
    report["true"] = {NAME: TRUE_MASS}
    report["relative error |m̂ − m|/m"] = float(abs(result.estimate[0] - TRUE_MASS) / TRUE_MASS)
    report["noise std [rad]"] = float(noise_std)
    return replace(result.solution, report=report)


def plots(solution, problem, out_dir) -> list[Path]:
    """The measured joint angles against the estimated model's."""
    from ..viz.estimation import plot_outputs
    from ..viz.figure import save_figure

    m = problem.measurements
    est = solution.report.get("estimate", {}).get(NAME, float("nan"))
    fig = plot_outputs(solution.times, solution.x[:, :m.values.shape[1]], m.times, m.values, m.names,
                       title=f"payload estimate {est:.4g} kg (true {TRUE_MASS} kg)")
    return [save_figure(fig, Path(out_dir) / "estimation_fit.png")]


EXAMPLES = [
    Example(
        name="arm_payload",
        description="7-joint arm (URDF): identify a 1.5 kg payload from 2 s of joint angles measured under a known "
                    "controller at 200 Hz (noise 1e-3 rad); data from an adaptive Runge-Kutta simulation.",
        factory=make_problem, scheme=Radau(3), coarse=MappingProxyType({"T": 25}),
        ipopt_options=MappingProxyType({"tol": 1e-10}), run=run_estimation, plots=plots,
    ),
]
