"""Closed-loop MPC: the controller tracks, re-solves do not rebuild, failures fall back, plants are exact."""

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.examples import mpc_cartpole, mpc_pushing
from pyrobocop.examples.mpc_examples import MPC_EXAMPLES
from pyrobocop.mpc import MPCController, MPCOptions, ProtocolPlant, run_closed_loop
from tests.toys import Cart


def sine(times):
    return 0.3 * np.sin(0.5 * times)


def test_controller_tracks_a_reference_against_a_heavier_plant_without_rebuilding():
    """Cart MPC (horizon 2 s, 0.1 s samples) tracking 0.3 sin(t/2) on a plant 20 % heavier: after the first
    second the position error stays below 0.05 m (measured 0.028; the cost's velocity term makes it lag), and 40
    steps build two solvers (cold, warm) and trace nothing."""
    model = Cart()
    compiled = P.compile(model, references={"ref": 0.0})
    traces = model.traces
    controller = MPCController(compiled, references={"ref": sine})
    loop = run_closed_loop(controller, ProtocolPlant(Cart(m=2.4), 0.1), [0.0, 0.0], 4.0)
    error = np.abs(loop.states[:, 0] - sine(loop.times))
    assert error[loop.times >= 1.0].max() < 0.05
    assert loop.fallbacks == 0 and len(loop.steps) == 40
    assert compiled.solver_builds == 2 and model.traces == traces
    assert all(s.wall_s >= s.solve_s > 0 for s in loop.steps)


def test_a_failed_step_falls_back_to_the_shifted_previous_plan():
    compiled = P.compile(Cart(), references={"ref": 0.0})
    controller = MPCController(compiled, MPCOptions(max_iter=50, sampling_time=0.2), references={"ref": sine})
    first = controller.step([0.0, 0.0], 0.0)
    assert not first.fallback and first.source == "solution"
    controller.options = MPCOptions(max_iter=1, sampling_time=0.2)  # too small a budget: the step fails
    assert controller.options.retry_cold  # and so does the cold retry
    failed = controller.step([0.3, 0.5], 0.2)
    assert failed.fallback and failed.source == "previous plan" and not failed.solution.success
    assert failed.iterations == 2  # the warm solve and the cold retry, one iteration each
    np.testing.assert_allclose(failed.control, first.solution.u[2, 0])  # two elements of 0.1 s later
    again = controller.step([0.3, 0.5], 0.4)
    np.testing.assert_allclose(again.control, first.solution.u[4, 0])


def test_protocol_plant_matches_the_exact_lcs_step():
    """The generic plant (one compiled sample, complementarity by homotopy) against the LCS enumeration."""
    dt = 0.05
    exact = mpc_cartpole.LCSPlant(dt, disturbance=None)
    generic = ProtocolPlant(mpc_cartpole.CartPoleWallsMPC(T=1, dt=dt), dt, substeps=mpc_cartpole.SUBSTEPS)
    for x, u in (([0.0, 0.3, 0.0, 1.0], [2.0]), ([0.05, -0.1, 0.2, -2.0], [-5.0]), ([0.0, 0.0, 0.0, 0.0], [0.0])):
        a, b = exact.step(np.array(x), np.array(u), 0.0), generic.step(np.array(x), np.array(u), 0.0)
        np.testing.assert_allclose(b.x, a.x, atol=1e-6)
        np.testing.assert_allclose(b.y[:, :2], a.y[:, :2], atol=1e-5)


def test_cartpole_closed_loop_uses_the_walls():
    loop = MPC_EXAMPLES["cartpole_softwalls"].coarse.run()  # 1 s: the first push at 0.5 s
    contact = mpc_cartpole.contact_steps(loop)
    assert contact.any()  # the pole is pushed into a wall and leans on it
    assert np.abs(loop.states[:, 1]).max() < 0.5
    assert np.median(loop.iterations) <= 5


def test_pushing_closed_loop_tracks_the_line():
    """1.5 s on the line, plant friction 20 % low: the slider stays within 5 mm of the reference."""
    loop = MPC_EXAMPLES["pushing"].coarse.run()
    assert mpc_pushing.tracking_error(loop).max() < 5e-3
    assert loop.fallbacks == 0


@pytest.mark.slow
@pytest.mark.parametrize("name", list(MPC_EXAMPLES))
def test_full_closed_loops(name):
    example = MPC_EXAMPLES[name]
    if name == "arm_mujoco":
        pytest.importorskip("mujoco", reason="MuJoCo is in the robotics extra: pip install '.[robotics]'")
    loop = example.settings.run()
    summary = example.summary(loop)
    if name == "arm_mujoco":
        _arm_holds_the_unknown_payload(example.settings, loop, summary)
    elif name == "pushing":
        assert summary["tracking_error_max_before_push_m"] < 0.01 and summary["final_error_m"] < 0.01
    else:
        # two pushes of 1.5 rad/s: the pole leans on the walls (|θ| measured ≤ 0.7) and is back within 0.15 of
        # upright (cart and angle) 2 s after the second one
        assert summary["max_abs_theta_rad"] < 0.8 and np.abs(summary["final_state"][:2]).max() < 0.15
    assert summary["fallbacks"] <= 0.1 * summary["steps"]


def _gravity(plant, q):
    """MuJoCo's own generalized gravity at rest (its bias forces with q̇ = 0) of the plant's model."""
    import mujoco

    data = mujoco.MjData(plant.model)
    data.qpos[:], data.qvel[:] = q, 0.0
    mujoco.mj_forward(plant.model, data)
    return data.qfrc_bias.copy()


def _arm_holds_the_unknown_payload(settings, loop, summary):
    """After 2 s the arm has settled near the goal (tool within 2 cm, measured 1.0 cm; speeds small) and the
    applied torques hold the plant against its own gravity, the 1 kg payload the controller does not know included
    (MuJoCo's bias forces; measured within 0.4 N m, while the payload alone weighs about 7 N m on the joints)."""
    from dataclasses import replace

    assert summary["final_tool_error_m"] < 0.02 and summary["final_speed_rad_s"] < 0.1
    q, tau = loop.states[-1, :7], loop.controls[-1]
    with_payload, without = _gravity(settings.plant(), q), _gravity(replace(settings, payload_kg=0.0).plant(), q)
    assert np.abs(with_payload - without).max() > 3.0  # the payload matters at this pose
    assert np.abs(tau - with_payload).max() < 1.0


@pytest.mark.parametrize("options, match", [
    ({"warm_start": "hot"}, "warm_start='hot'"),
    ({"max_iter": 0}, "max_iter=0"),
    ({"sampling_time": -1.0}, "sampling_time=-1.0"),
    ({"max_wall_time": float("nan")}, "max_wall_time=nan"),
])
def test_bad_mpc_options(options, match):
    with pytest.raises(P.IncompatibleOptionsError, match=match):
        MPCOptions(**options)


def test_sampling_time_must_be_whole_elements():
    compiled = P.compile(Cart())
    with pytest.raises(P.IncompatibleOptionsError, match=r"sampling_time 0.15 s must be a whole number"):
        MPCController(compiled, MPCOptions(sampling_time=0.15))


def test_cli_runs_a_closed_loop(tmp_path, capsys):
    from pyrobocop.cli.main import main

    assert main(["mpc"]) == 0 and "cartpole_softwalls" in capsys.readouterr().out
    assert main(["mpc", "nope"]) == 2 and "unknown MPC example 'nope'" in capsys.readouterr().err
    assert main(["mpc", "cartpole_softwalls", "--coarse", "--quiet", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "median_s" in out and "fallbacks" in out
    assert {p.name for p in tmp_path.iterdir()} == {"closed_loop.npz", "summary.json", "closed_loop.png"}
