"""Pushing with a fixed sequence of sticking-contact modes and unknown durations, and enumeration of sequences.

Ported from the original PyRoboCOP's hybrid pusher example (docs/examples/mode-sequence.md), written from its problem
definition. Two forms of the same problem:

* ``HybridPlanarPusher``: the original's recipe in the protocol form (durations as parameters, normalised time on
  [0, 2], dynamics chosen by ``if t <= 1.0`` on the collocation time inside ``constraint``);
* ``pushing_sequence``: the same problem stated with ``pyrobocop.Mode`` / ``ModeSequence`` (any faces, any length),
  and ``pushing_enumeration`` over the slider's four faces.

Objectives: reach x(tf) = (0, 0, π) from x(0) = (0, 0, 0) in minimum total time, pushing on the left face and then on
the top face; the paper reports 12.36 s in mode 1 and 0.56 s in mode 2 (docs/examples/mode-sequence.md). Then rank every
sequence
of one or two faces by total time: lengths 1 and 2, a face may repeat (4 + 16 = 20 sequences), each mode's duration
in [0.01, 100] s with guess 10 s, states seeded on the straight line from start to goal (from the all-zero guess
IPOPT declares most single-face sequences locally infeasible although they are feasible).

Model quirks (docs/reference/original-quirks.md), both reproduced by ``original=True`` and both needed for the
published durations:

1. ⚑ The force components stay in body axes whatever the face: u0 acts along +x_b and u1 along +y_b, the friction
   cone |u1| <= μ u0 is taken about +x_b, and only the contact point moves with the face. On the top face this is a
   force along the face, bounded by friction about the face's tangent. ``original=False`` (the default) turns
   (f_n, f_t) into the face's inward normal and tangent.
2. The original bounds ``xdot`` in [-5, 5]. With the minimum-time recipe xdot is dx/dτ = t_m ẋ, so the bound is
   |ẋ| <= 5/t_m in physical time: it depends on the unknown duration, and it is active (the slider's rotation rate
   in mode 1). Without it the original's model reaches the goal in 6.64 + 0.49 s. ``original=True`` keeps it
   (``normalized_rate_bound=5``); the default drops it (physical rates here are below 1 m/s and 1 rad/s anyway).
"""

from __future__ import annotations

import functools
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..modes.results import physical_time
from ..modes.sequence import ModeSequenceProblem
from ..modes.spec import Mode, ModeSequence
from ..transcription.schemes import Radau
from .labels import Labelled
from .pushing import HALF_SIDE, LIMIT_SURFACE, MU, PUSHER_RADIUS
from .registry import Example

# ---- pusher-slider model constants (docs/examples/pushing.md), shared with pushing with slipping
# HALF_SIDE: slider half-side hl [m]; MU: pusher-slider friction; LIMIT_SURFACE: diagonal of L, twist = L · wrench.
FACES = ("left", "top", "right", "bottom")
#: contact point of each face in the body frame [m]
CONTACT_POINTS = HALF_SIDE * np.array([[-1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [0.0, -1.0]])
#: inward normal of each face (the direction a pusher on that face pushes) in the body frame
INWARD_NORMALS = np.array([[1.0, 0.0], [0.0, -1.0], [-1.0, 0.0], [0.0, 1.0]])
F_N_MAX = 0.5  #: bound on the normal force [N]
F_T_MAX = 1.0  #: bound on the tangential force [N] (friction binds first: |f_t| <= μ f_n <= 0.15)


def face_index(face: int | str) -> int:
    if isinstance(face, str):
        if face not in FACES:
            raise ValueError(f"unknown face {face!r}; expected one of {FACES}")
        return FACES.index(face)
    if face not in range(4):
        raise ValueError(f"face index must be 0..3 ({', '.join(FACES)}); got {face!r}")
    return int(face)


def body_force(face: int, u: Any, original: bool) -> tuple[Any, Any]:
    """The contact force in body axes from u = (f_n, f_t)."""
    if original:  # ⚑ body-axis components whatever the face
        return u[0], u[1]
    n = INWARD_NORMALS[face]
    tangent = (-n[1], n[0])
    return n[0] * u[0] + tangent[0] * u[1], n[1] * u[0] + tangent[1] * u[1]


def world_rates(face: int, x: Any, u: Any, original: bool) -> list:
    """ẋ_world = R(θ) L Jᵀ F for sticking contact on ``face``: J = [[1, 0, -p_y], [0, 1, p_x]]."""
    fx, fy = body_force(face, u, original)
    px, py = CONTACT_POINTS[face]
    Ld = LIMIT_SURFACE
    vx, vy, w = Ld[0] * fx, Ld[1] * fy, Ld[2] * (px * fy - py * fx)
    c, s = np.cos(x[2]), np.sin(x[2])
    return [c * vx - s * vy, s * vx + c * vy, w]


def cone_rows(y: Any, u: Any) -> list:
    """Friction cone |f_t| <= μ f_n with slacks y0 = f_t + μ f_n >= 0, y1 = f_t − μ f_n <= 0."""
    return [y[0] - u[1] - MU * u[0], y[1] - u[1] + MU * u[0]]


STATE_BOUNDS = (np.array([-5.0, -5.0, -2 * np.pi]), np.array([5.0, 5.0, 2 * np.pi]))
SLACK_BOUNDS = (np.array([0.0, -np.inf]), np.array([np.inf, 0.0]))
FORCE_BOUNDS = (np.array([0.0, -F_T_MAX]), np.array([F_N_MAX, F_T_MAX]))
START = np.zeros(3)
GOAL = np.array([0.0, 0.0, np.pi])
#: The physical model's default goal. With forces along each face's normal and tangent, the top face alone turns the
#: slider in place to (0, 0, π), so that goal leaves the left-face mode at its lower bound; this goal, half a metre
#: ahead and turned, needs both modes, each for a duration well inside its bounds.
SHOWCASE_GOAL = np.array([0.5, 0.2, np.pi])


class HybridPlanarPusher(Labelled):
    """Push a square slider from (0, 0, 0) to (0, 0, π) in minimum time: first on one face, then on another.

    The original's recipe (docs/reference/protocol.md): parameters p = (t1, t2), the durations of the two modes;
    normalised time on [0, 2] with ``times = (2/T)·[0..T]``; ``constraint`` picks mode 0 for ``t <= 1.0`` and mode
    1 otherwise and writes ``c[0:3] = −xdot + t_m R(θ) L J_mᵀ F``; ``objective_mayer = t1 + t2``.

    State x = (x, y [m], θ [rad]) of the slider; control u = (f_n, f_t) [N]; algebraic y = friction slacks
    (y0 = f_t + μ f_n >= 0, y1 = f_t − μ f_n <= 0; rows ``c[3] = y0 − u1 − μ u0``, ``c[4] = y1 − u1 + μ u0``);
    n_d = 3, n_a = 2, n_u = 2, n_p = 2, n_cc = 0.

    Bounds: x ∈ [−5, 5]² × [−2π, 2π]; f_n ∈ [0, 0.5], f_t ∈ [−1, 1]; dx/dτ ∈ [−5, 5]³ when
    ``normalized_rate_bound = 5`` (see the module docstring; default 5 with ``original=True``, free otherwise);
    t1 ∈ [0.01, 100], t2 ∈ [0.01, 200], guess (10, 20). x(0) = 0, x(tf) = ``goal`` exactly. Guess zeros.

    ``faces``: the two faces in order (names or indices 0..3: left, top, right, bottom). ``original=True`` keeps
    the body-axis force quirk (module docstring); with it the solution matches the published 12.36 s and 0.56 s.
    ``goal``: the final pose; by default the original's (0, 0, π) with ``original=True`` and ``SHOWCASE_GOAL``
    otherwise (the physical model reaches (0, 0, π) with the second face alone).
    """

    def __init__(self, T: int = 200, faces: tuple = ("left", "top"), *, original: bool = False,
                 normalized_rate_bound: float | None = None, goal=None) -> None:
        self.T = int(T)
        if self.T < 2 or self.T % 2:
            raise ValueError(f"T must be an even number of elements (T/2 per mode); got {T!r}")
        if len(faces) != 2:
            raise ValueError(f"HybridPlanarPusher has two modes; got faces {faces!r}")
        self.faces = tuple(face_index(f) for f in faces)
        self.original = bool(original)
        if normalized_rate_bound is None:
            normalized_rate_bound = 5.0 if self.original else np.inf
        self.rate_bound = float(normalized_rate_bound)
        self.times = (2.0 / self.T) * np.arange(self.T + 1)
        default = GOAL if self.original else SHOWCASE_GOAL
        self.goal = np.array(default if goal is None else goal, dtype=float).reshape(3)

    LABELS = {"x": ("x [m]", "y [m]", "θ [rad]"), "y": ("f_t + μ f_n [N]", "f_t − μ f_n [N]"),
              "u": ("f_n [N]", "f_t [N]"), "p": ("duration 1 [s]", "duration 2 [s]")}

    def get_info(self):
        return 3, 2, 2, 2, 0, self.T, self.times, 0, 0

    def bounds(self, t):
        r = self.rate_bound
        lb = np.concatenate([STATE_BOUNDS[0], [-r, -r, -r], SLACK_BOUNDS[0], FORCE_BOUNDS[0]])
        ub = np.concatenate([STATE_BOUNDS[1], [r, r, r], SLACK_BOUNDS[1], FORCE_BOUNDS[1]])
        return lb, ub

    def bounds_finaltime(self):
        return self.goal.copy(), self.goal.copy()

    def initialpoint(self, t):
        return np.zeros(3), np.zeros(3), np.zeros(2), np.zeros(2)

    def initialcondition(self):
        return START.copy()

    def bounds_params(self):
        return np.array([0.01, 0.01]), np.array([100.0, 200.0])

    def initialpoint_params(self):
        return np.array([10.0, 20.0])

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def objective_mayer(self, x0, xf, params):
        return params[0] + params[1]

    def physical_time(self, t, params):
        """Seconds: mode m spans τ ∈ [m, m+1] and lasts params[m]."""
        return physical_time(t, params[:2])

    def constraint(self, c, t, x, xdot, y, u, params):
        if t <= 1.0:
            face, duration = self.faces[0], params[0]
        else:
            face, duration = self.faces[1], params[1]
        rates = world_rates(face, x, u, self.original)
        for i in range(3):
            c[i] = -xdot[i] + duration * rates[i]
        c[3], c[4] = cone_rows(y, u)


# ---- the same problem with the Mode API ---------------------------------------------------------------------------
class FaceDynamics:
    """ẋ of sticking contact on one face (a picklable callable, for parallel enumeration)."""

    def __init__(self, face: int, original: bool) -> None:
        self.face, self.original = face, original

    def __call__(self, x, y, u):
        return world_rates(self.face, x, u, self.original)


def friction_cone(x, y, u):
    return cone_rows(y, u)


def face_mode(face: int | str, *, original: bool = False, duration: tuple[float, float] = (0.01, 100.0),
              duration_guess: float = 10.0) -> Mode:
    """Sticking contact on ``face`` as a ``Mode`` (states (x, y, θ), y = friction slacks, u = (f_n, f_t))."""
    i = face_index(face)
    return Mode(name=FACES[i], n_d=3, n_a=2, n_u=2, dynamics=FaceDynamics(i, original), algebraic=friction_cone,
                x_bounds=STATE_BOUNDS, y_bounds=SLACK_BOUNDS, u_bounds=FORCE_BOUNDS, duration=duration,
                duration_guess=duration_guess)


def face_modes(original: bool = False) -> tuple[Mode, ...]:
    """Sticking contact on each of the four faces, in the order left, top, right, bottom."""
    return tuple(face_mode(f, original=original) for f in FACES)


_NAMING = HybridPlanarPusher(T=2)  # the same variables as the Mode API's problem (less its mode-specific p names)


def sequence_options(original: bool = False, elements: int = 100, state_guess: str = "modes") -> dict[str, Any]:
    """The ``ModeSequence`` keywords of the pushing task (also used for the enumeration)."""
    return {"initial_state": START, "final_state": GOAL, "elements": elements,
            "normalized_rate_bounds": (-5.0, 5.0) if original else None, "state_guess": state_guess,
            "name": "pushing", "names": _NAMING.get_variable_names(), "units": _NAMING.get_variable_units()}


def pushing_sequence(faces: tuple = ("left", "top"), *, original: bool = False, elements: int = 100,
                     state_guess: str = "modes") -> ModeSequence:
    """The fixed-sequence pushing task with the Mode API. For left → top with the default zero guess it is the
    same NLP as ``HybridPlanarPusher`` (duration bounds (0.01, 100), (0.01, 200) and guesses 10, 20 as the
    original, for the first two modes)."""
    modes = [face_mode(f, original=original) for f in faces]
    if len(modes) >= 2:
        modes[1] = replace(modes[1], duration=(0.01, 200.0), duration_guess=20.0)
    return ModeSequence(modes=modes, **sequence_options(original, elements, state_guess))


def pushing_problem(T: int = 100, faces: tuple = ("left", "top"), *, original: bool = False) -> ModeSequenceProblem:
    """``pushing_sequence`` as a protocol problem, ``T`` elements per mode."""
    return pushing_sequence(faces, original=original, elements=T).problem(Radau(1))


def enumerate_faces(T: int = 50, max_length: int = 2, *, original: bool = False, workers: int | None = None):
    """Every sequence of 1..max_length sticking faces (repeats included: 4 + 16 for length 2), ``T`` elements per
    mode, states seeded on the straight line from start to goal; returns the ``EnumerationResult``."""
    from ..modes.enumerate import enumerate_mode_sequences

    return enumerate_mode_sequences(face_modes(original), max_length, workers=workers,
                                    **sequence_options(original, T, state_guess="linear"))


def run_enumeration(T: int = 50, max_length: int = 2, *, original: bool = False, workers: int | None = None,
                    scheme=None, verbose: bool = False):
    """``enumerate_faces`` for the example registry: the best sequence's ``Solution`` (normalised time), with the
    best sequence, its durations and the ranking table in ``report``."""
    from ..modes.enumerate import enumerate_mode_sequences

    result = enumerate_mode_sequences(face_modes(original), max_length, workers=workers, scheme=scheme,
                                      **sequence_options(original, T, state_guess="linear"))
    best = result.best
    if best is None:
        raise RuntimeError("no face sequence solved:\n" + result.table())
    report = {"best sequence": " -> ".join(best.sequence), "durations [s]": best.durations.tolist(),
              "faces": [face_index(f) for f in best.sequence], "original": original,
              "ranking": {"text": "ranking:\n" + result.table()}}  # shown as written, aligned
    return replace(best.solution.solution, report=report)


#: The durations (mode 1, mode 2) the original publishes for its own (body-axis force) model.
PUBLISHED_DURATIONS = "12.36 and 0.56"


def run_fixed(T: int = 200, *, original: bool = False, scheme=None, verbose: bool = False):
    """Solve ``HybridPlanarPusher`` and report the time in each mode; the published durations are reported as
    such with ``original=True`` and labelled as the other model's otherwise."""
    from .._solve import solve

    sol = solve(HybridPlanarPusher(T, original=original), scheme, verbose=verbose)
    r = mode_report(sol)
    report = {"time in mode 1 (left face) [s]": r["t1_s"], "time in mode 2 (top face) [s]": r["t2_s"],
              "total [s]": r["total_s"], "original model": original}
    if original:
        report["published [s]"] = PUBLISHED_DURATIONS
    else:  # the published numbers belong to the original's body-axis forces: never shown as if comparable
        report["published for the original model [s]"] = (
            f"{PUBLISHED_DURATIONS} with body-axis forces (mode_sequence_original, --original); not this model, "
            "whose forces act along the face normal and tangent")
    return replace(sol, report=report)


def mode_report(solution) -> dict[str, Any]:
    """Durations per mode of a two-mode pushing solution (normalised time on [0, 2], p = (t1, t2))."""
    return {"t1_s": float(solution.p[0]), "t2_s": float(solution.p[1]), "total_s": float(solution.p[:2].sum())}


def plots(solution, problem, out_dir, gif: bool = False) -> list[Path]:
    """Slider frames with the active face marked, the inputs per mode in physical time, and (``gif``) the
    sequence animated."""
    from ..modes.results import split_by_mode
    from ..viz.figure import save_figure
    from ..viz.modes import animate_sequence, plot_mode_inputs, plot_slider_frames

    if "faces" in solution.report:  # an enumeration's best sequence
        faces = list(solution.report["faces"])
    elif isinstance(problem, ModeSequenceProblem):
        faces = [face_index(m.name) for m in problem.sequence.modes]
    else:
        faces = list(problem.faces)
    names = [FACES[f] for f in faces]
    msol = split_by_mode(solution, names)
    out = Path(out_dir)
    written = [
        save_figure(plot_slider_frames(msol, faces, HALF_SIDE, CONTACT_POINTS, INWARD_NORMALS, PUSHER_RADIUS),
                    out / "mode_frames.png"),
        save_figure(plot_mode_inputs(msol, labels=("f_n [N]", "f_t [N]")), out / "mode_inputs.png"),
    ]
    if gif:
        written.append(animate_sequence(msol, faces, HALF_SIDE, CONTACT_POINTS, INWARD_NORMALS,
                                        out / "mode_sequence.gif", PUSHER_RADIUS))
    return written


EXAMPLES = [
    Example(
        name="mode_sequence",
        description="Pushing, left then top face, to (0.5 m, 0.2 m, π) in minimum time, durations unknown "
                    "(physical face forces).",
        factory=HybridPlanarPusher,
        scheme=Radau(1),
        coarse=MappingProxyType({"T": 40}),
        run=run_fixed,
        plots=plots,
    ),
    Example(
        name="mode_sequence_original",
        description="Pushing, left then top face, as the original (body-axis forces): published 12.36 s + 0.56 s.",
        factory=functools.partial(HybridPlanarPusher, original=True),
        scheme=Radau(1),
        coarse=MappingProxyType({"T": 40}),
        run=functools.partial(run_fixed, original=True),
        plots=plots,
    ),
    Example(
        name="mode_enumeration",
        description="Pushing from (0, 0, 0) to (0, 0, π): every sequence of one or two sticking faces, ranked.",
        factory=pushing_problem,
        scheme=Radau(1),
        coarse=MappingProxyType({"T": 20}),
        run=run_enumeration,
        plots=plots,
    ),
]


def main() -> None:  # pragma: no cover - command-line demonstration
    """``python -m pyrobocop.examples.mode_sequence``: solve both settings and print the durations."""
    from .._solve import solve

    for original in (True, False):
        sol = solve(HybridPlanarPusher(original=original))
        r = mode_report(sol)
        published = f" (published {PUBLISHED_DURATIONS} s)" if original else ""
        print(f"original={original}: {sol.status.name}, time in mode 1 = {r['t1_s']:.4f} s, "  # noqa: T201
              f"mode 2 = {r['t2_s']:.4f} s{published}, {sol.iterations} iterations")


if __name__ == "__main__":  # pragma: no cover
    main()
