"""Closed-loop MPC benchmark: per-step time, IPOPT iterations and tracking error of the MPC examples.

    python bench/bench_mpc.py                       # the two examples, every variant, markdown to stdout
    python bench/bench_mpc.py --example cartpole_softwalls --duration 2
    python bench/bench_mpc.py --solvers --repeat 3    # IPOPT, FATROP and the real-time iteration side by side
    python bench/bench_mpc.py --solvers --example cartpole cartpole_softwalls pushing   # with the contact-free one

Examples: ``pushing`` (frictional contact, the complementarity of the pusher-slider), ``cartpole_softwalls`` (the
LCS cart-pole, contact with two soft walls) and ``cartpole`` (the nonlinear cart-pole balanced at the upright, no
contact and no complementarity: ``Balance`` and ``RK4Plant`` below, pushed like the soft-walls one).

Variants, run one after the other in this process on the same closed loop (same plant, disturbances, grid):

* ``compiled``: the example's controller (``pyrobocop.compile`` once, warm start from the previous plan shifted by
  one sample) with the example's complementarity reformulation, and with the alternatives beside it;
* ``rebuild``: the same controller rebuilding everything every step (a new ``CompiledProblem``, i.e. what
  ``pyrobocop.solve`` does: read the class, transcribe, differentiate, build IPOPT) and solving cold.

Per controller step: wall time (median, 95th percentile, max), CPU time of this process (``process_time``: robust
to the other processes on a shared machine), IPOPT iterations (median, max), fallbacks (failed steps), and the
overhead outside IPOPT of ``CompiledProblem.resolve`` (everything but the IPOPT call; see ``bench_resolve.py``) as
a share of its wall time. The tracking error is the example's (pushing: distance to the reference path; cart-pole:
RMS of θ about the upright). The original PyRoboCOP's one-shot pushing solve took 5.7 s (its paper's machine).

``--solvers``: the examples' own controller (their reformulation and budget) with each solver of ``SOLVERS``,
``--repeat`` times in alternation; per variant the median over the repeats of: the controller's construction
(compile, and the solvers it builds before the first step, ``MPCOptions.prepare_solvers``), solver build time
(every option set's solver, the stage-wise reformulation included, wherever it is built), the solvers built during
the loop (0 when the constructor built them all), the first step's wall time, per-step wall time (median, p95,
max), the step's CPU time (``process_time``: robust to the machine's load), time inside the solver per step,
solver iterations per step, fallbacks and the tracking error (the closed loops are deterministic: one value);
speed-up = IPOPT's median step / the variant's (wall and CPU), and the p95 step against IPOPT's.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import pyrobocop as P  # noqa: E402
from pyrobocop.examples import mpc_cartpole, mpc_pushing  # noqa: E402
from pyrobocop.mpc import MPCController, MPCOptions, PlantStep  # noqa: E402
from pyrobocop.mpc.loop import run_closed_loop  # noqa: E402
from pyrobocop.nlp.ipopt import IpoptSolver  # noqa: E402
from pyrobocop.nlp.stagewise import stagewise  # noqa: E402
from pyrobocop.parametric import compiled as compiled_module  # noqa: E402
from pyrobocop.parametric.compiled import CompiledProblem  # noqa: E402

TARGETS = {"pushing": "median ≤ 15 ms, p95 ≤ 40 ms (horizon 30)", "cartpole_softwalls": "median ≤ 5 ms (horizon 20)"}
ORIGINAL_PUSHING_S = 5.7

#: the contact-free cart-pole: point-mass pole on a cart, kg, kg, m, m/s²; |u| bound N; Q diagonal and R
FREE_MC, FREE_MP, FREE_L, FREE_G, FREE_U_MAX = 1.0, 1.0, 0.75, 9.8, 20.0
FREE_Q, FREE_R = (10.0, 10.0, 1.0, 1.0), 0.1


def free_cartpole_rates(x, u, sin=np.sin, cos=np.cos):
    """ẋ of the cart-pole without walls, x = [x_cart, θ, ẋ_cart, θ̇] (θ from the upright), u = force; written once
    for the model (CasADi scalars) and the plant (floats)."""
    s, c = sin(x[1] + np.pi), cos(x[1] + np.pi)  # the angle from hanging down
    den = FREE_MC + FREE_MP * s**2
    acc = (u + FREE_MP * s * (FREE_L * x[3] ** 2 + FREE_G * c)) / den
    alpha = (-u * c - FREE_MP * FREE_L * x[3] ** 2 * c * s - (FREE_MC + FREE_MP) * FREE_G * s) / (FREE_L * den)
    return [x[2], x[3], acc, alpha]


class Balance:
    """Balance the contact-free cart-pole at the upright: ``∫ x' Q x + R u² dt`` over ``T`` elements of ``dt`` s,
    |u| ≤ ``FREE_U_MAX`` (T = 20: 104 variables, 80 rows, no complementarity)."""

    def __init__(self, T: int = 20, dt: float = 0.05) -> None:
        self.T, self.times = int(T), float(dt) * np.arange(int(T) + 1)

    def get_info(self):
        return 4, 0, 1, 0, 0, self.T, self.times, 0, 0

    def bounds(self, t):
        return np.r_[np.full(8, -np.inf), -FREE_U_MAX], np.r_[np.full(8, np.inf), FREE_U_MAX]

    def initialpoint(self, t):
        return np.zeros(4), np.zeros(4), np.zeros(0), np.zeros(1)

    def initialcondition(self):
        return np.zeros(4)

    def objective(self, t, x, xdot, y, u, params):
        return sum(w * x[i] ** 2 for i, w in enumerate(FREE_Q)) + FREE_R * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        rates = free_cartpole_rates(x, u[0])
        for i in range(4):
            c[i] = -xdot[i] + rates[i]


class RK4Plant:
    """The contact-free cart-pole stepped by classical Runge-Kutta, ``substeps`` per sample, the control held; the
    pushes of the soft-walls example (``mpc_cartpole.kicks``: θ̇ jumps of ±1.5 rad/s at 0.5 s and 2 s)."""

    def __init__(self, sampling_time: float, substeps: int = 10) -> None:
        self.h, self.substeps = sampling_time / substeps, int(substeps)

    def _rates(self, x: np.ndarray, u: float) -> np.ndarray:
        return np.array(free_cartpole_rates(x, u))

    def step(self, x, control, t, y_plan=None):
        kick = mpc_cartpole.kicks(t, x)
        u, h = float(np.asarray(control).reshape(-1)[0]), self.h
        states = [np.asarray(x, dtype=float) + kick]
        for _ in range(self.substeps):
            z = states[-1]
            k1 = self._rates(z, u)
            k2 = self._rates(z + h / 2 * k1, u)
            k3 = self._rates(z + h / 2 * k2, u)
            k4 = self._rates(z + h * k3, u)
            states.append(z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
        return PlantStep(x=states[-1], states=np.array(states), y=np.zeros((self.substeps, 0)),
                         u=np.full((self.substeps, 1), u), kick=kick, residual=0.0)


@dataclasses.dataclass(frozen=True)
class CartPoleFreeMPC:
    """The contact-free cart-pole's closed loop, with the soft-walls example's horizon, sampling, duration, pushes
    and budget (T = 20, 0.05 s, 4 s, 60 iterations)."""

    horizon: int = mpc_cartpole.HORIZON
    sampling_time: float = mpc_cartpole.SAMPLING_TIME
    duration: float = mpc_cartpole.DURATION
    complementarity: object = None
    complementarity_tol: float = 1e-6
    max_iter: int = 60
    solver: object = None

    def controller(self) -> MPCController:
        compiled = CompiledProblem(Balance(self.horizon, self.sampling_time), P.Radau(1))
        return MPCController(compiled, MPCOptions(max_iter=self.max_iter, solver=self.solver))

    def plant(self) -> RK4Plant:
        return RK4Plant(self.sampling_time)


def _settings(name: str):
    return {"pushing": mpc_pushing.PushingMPC, "cartpole_softwalls": mpc_cartpole.CartPoleMPC,
            "cartpole": CartPoleFreeMPC}[name]()


class Timed:
    """Wraps ``CompiledProblem.resolve`` (the controller's re-solve) to record its wall and CPU time (the overhead
    share needs both ends)."""

    def __init__(self, compiled: CompiledProblem) -> None:
        self.compiled, self.records = compiled, []
        self._resolve = compiled.resolve
        compiled.resolve = self.resolve

    def resolve(self, **kwargs):
        start, cpu = time.perf_counter(), time.process_time()
        sol = self._resolve(**kwargs)
        self.records.append((time.perf_counter() - start, time.process_time() - cpu, sol.wall_solve_s))
        return sol


class Rebuilding(MPCController):
    """The same controller, rebuilding the compiled problem every step and solving cold."""

    def __init__(self, make, *args, **kwargs) -> None:
        self.make = make
        super().__init__(make(), *args, **kwargs)

    def step(self, measured_state, t):
        start = time.perf_counter()
        self.compiled = self.make()
        self.reset()
        step = super().step(measured_state, t)
        return dataclasses.replace(step, wall_s=time.perf_counter() - start)


def _controllers(name: str, settings, rebuild: bool):
    """(label, controller factory, settings) for every variant of one example."""
    if name == "pushing":
        model = lambda: mpc_pushing.PushingTracking(settings.horizon, settings.sampling_time)  # noqa: E731
        kwargs = {"references": {"ref": np.zeros(3)}}
        refs = {"ref": mpc_pushing.reference_path}
        alternatives = (P.PerElement(delta=1e-4), P.PerPair(delta=1e-4), P.Penalty(weight=10.0))
    elif name == "cartpole":
        model = lambda: Balance(settings.horizon, settings.sampling_time)  # noqa: E731
        kwargs, refs = {}, {}
        alternatives = (None,)  # no pairs: no reformulation to compare
    else:
        model = lambda: mpc_cartpole.CartPoleWallsMPC(settings.horizon, settings.sampling_time)  # noqa: E731
        kwargs, refs = {}, {}
        alternatives = (P.Penalty(weight=100.0), P.PerElement(delta=1e-3), P.PerPair(delta=1e-4))
    options = settings.controller().options
    out = []
    for cc in alternatives:
        def make(cc=cc):
            return CompiledProblem(model(), P.Radau(1), complementarity=cc,
                                   complementarity_tol=settings.complementarity_tol, **kwargs)
        out.append((f"compiled, warm, {cc!r}", lambda make=make: MPCController(make(), options, references=refs)))
        if rebuild and cc == settings.complementarity:
            out.append((f"rebuild every step, cold, {cc!r}",
                        lambda make=make: Rebuilding(make, options, references=refs)))
    return out


def _error(name: str, loop) -> str:
    if name == "pushing":
        e = mpc_pushing.tracking_error(loop)
        return f"{1e3 * np.sqrt(np.mean(e**2)):.2f} / {1e3 * e.max():.2f} mm"
    return f"{np.sqrt(np.mean(loop.states[:, 1] ** 2)):.3f} rad"


def _step_cpu(controller) -> list[float]:
    """Record the CPU time of every ``controller.step`` (the plant's simulation is not the controller's)."""
    cpu: list[float] = []
    step = controller.step

    def timed(*args, **kwargs):
        start = time.process_time()
        out = step(*args, **kwargs)
        cpu.append(time.process_time() - start)
        return out

    controller.step = timed
    return cpu


def run(name: str, duration: float | None, rebuild: bool) -> list[str]:
    settings = _settings(name)
    if duration is not None:
        settings = dataclasses.replace(settings, duration=duration)
    rows = []
    for label, factory in _controllers(name, settings, rebuild):
        controller = factory()
        timed = None if isinstance(controller, Rebuilding) else Timed(controller.compiled)
        cpu = _step_cpu(controller)
        loop = run_closed_loop(controller, settings.plant(), np.zeros(4), settings.duration)
        tm = loop.timing()
        share = "–"
        if timed is not None:
            rec = np.array(timed.records)
            share = f"{100 * np.median((rec[:, 0] - rec[:, 2]) / rec[:, 0]):.1f} %"
        rows.append(f"| {name} | {label} | {1e3 * tm['median_s']:.1f} | {1e3 * tm['p95_s']:.1f} | "
                    f"{1e3 * tm['max_s']:.1f} | {1e3 * np.median(cpu):.1f} | {tm['median_iterations']:.0f} / "
                    f"{loop.iterations.max()} | {loop.fallbacks}/{len(loop.steps)} | {_error(name, loop)} | {share} |")
        print(rows[-1], flush=True)
    return rows


#: label -> solver of the compared variants (None: IPOPT, the examples' default).
SOLVERS = {
    "IPOPT": None,
    "FATROP": P.Fatrop(),
    "FATROP, acceptable 1e-4 after 3": P.Fatrop(options={"tol_acceptable": 1e-4, "acceptable_iter": 3}),
    "RTI, qpOASES": P.RTI(qpsol="qpoases"),
    "RTI, HPIPM": P.RTI(qpsol="hpipm"),
}


class SolverBuilds:
    """Times every solver a compiled problem builds (``_SolverMaker._solver`` calls that add one)."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self._solver = compiled_module._SolverMaker._solver
        builds = self

        def timed(maker, *args, **kwargs):
            before, start = len(maker.compiled._solvers), time.perf_counter()
            out = builds._solver(maker, *args, **kwargs)
            if len(maker.compiled._solvers) > before:
                builds.seconds += time.perf_counter() - start
            return out

        compiled_module._SolverMaker._solver = timed

    def close(self) -> None:
        compiled_module._SolverMaker._solver = self._solver


def _solver_run(settings, solver, name: str) -> dict:
    builds = SolverBuilds()
    try:
        start = time.perf_counter()
        controller = dataclasses.replace(settings, solver=solver).controller()
        construct_s = time.perf_counter() - start
        built = controller.compiled.solver_builds
        cpu = _step_cpu(controller)
        loop = run_closed_loop(controller, settings.plant(), np.zeros(4), settings.duration)
    finally:
        builds.close()
    wall = 1e3 * np.array([s.wall_s for s in loop.steps])
    inside = 1e3 * np.array([s.solve_s for s in loop.steps])
    return {"compile": construct_s, "build": builds.seconds, "loop_builds": controller.compiled.solver_builds - built,
            "first": wall[0], "median": np.median(wall), "cpu": 1e3 * np.median(cpu), "p95": np.percentile(wall, 95),
            "max": wall.max(),
            "inside": np.median(inside), "it": np.median(loop.iterations), "it_max": loop.iterations.max(),
            "fallbacks": f"{loop.fallbacks}/{len(loop.steps)}", "error": _error(name, loop)}


def run_solvers(name: str, duration: float | None, repeat: int) -> None:
    settings = _settings(name)
    if duration is not None:
        settings = dataclasses.replace(settings, duration=duration)
    runs: dict[str, list[dict]] = {label: [] for label in SOLVERS}
    for _ in range(repeat):  # alternate, so the machine's load drifts over all variants alike
        for label, solver in SOLVERS.items():
            runs[label].append(_solver_run(settings, solver, name))
    keys = ("compile", "build", "first", "median", "p95", "max", "cpu", "inside", "it")
    base = {k: np.median([r[k] for r in runs["IPOPT"]]) for k in ("median", "p95", "cpu")}
    for label, rs in runs.items():
        med = {k: np.median([r[k] for r in rs]) for k in keys}
        last = rs[-1]
        print(f"| {name} | {label} | {med['compile']:.2f} | {1e3 * med['build']:.0f} | "
              f"{max(r['loop_builds'] for r in rs)} | {med['first']:.1f} | {med['median']:.2f} | "
              f"{med['p95']:.2f} | {med['max']:.1f} | {med['cpu']:.2f} | {med['inside']:.2f} | "
              f"{base['median'] / med['median']:.2f} | {base['cpu'] / med['cpu']:.2f} | "
              f"{med['p95'] / base['p95']:.2f} | {med['it']:.0f} / {last['it_max']} | {last['fallbacks']} | "
              f"{last['error']} |", flush=True)


def build_scaling(horizons: list[int]) -> None:
    """Solver build time against the horizon (cart-pole with soft walls, the example's penalty): IPOPT on the
    structured derivatives, FATROP and RTI-HPIPM on the stage-wise form (its reformulation included)."""
    print("| horizon T | compile s | IPOPT build ms | stage-wise form ms | FATROP build ms | RTI, HPIPM build ms |")
    print("|---|---|---|---|---|---|")
    for T in horizons:
        start = time.perf_counter()
        compiled = CompiledProblem(mpc_cartpole.CartPoleWallsMPC(T, 0.05), P.Radau(1), complementarity=P.Penalty(100.0))
        compile_s = time.perf_counter() - start
        times = []
        nlp = compiled.nlp
        for make in (lambda: IpoptSolver(nlp), lambda: stagewise(nlp),  # noqa: B023 - called in this iteration
                     lambda: P.Fatrop().solver(nlp, {}), lambda: P.RTI(qpsol="hpipm").solver(nlp, {})):  # noqa: B023
            start = time.perf_counter()
            make()
            times.append(1e3 * (time.perf_counter() - start))
        print(f"| {T} | {compile_s:.2f} | " + " | ".join(f"{t:.0f}" for t in times) + " |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--example", choices=("pushing", "cartpole_softwalls", "cartpole"), nargs="*",
                        default=["cartpole_softwalls", "pushing"],
                        help="cartpole: the contact-free cart-pole (not in the default set)")
    parser.add_argument("--duration", type=float, help="closed-loop seconds (default: the example's)")
    parser.add_argument("--no-rebuild", action="store_true", help="skip the rebuild-every-step variant")
    parser.add_argument("--solvers", action="store_true", help="compare IPOPT, FATROP and RTI (SOLVERS) instead")
    parser.add_argument("--repeat", type=int, default=3, help="alternating repeats of --solvers (default 3)")
    parser.add_argument("--build-horizons", type=int, nargs="*", metavar="T",
                        help="instead: solver build times for these horizons (cart-pole with soft walls)")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{v:.1f}' for v in os.getloadavg())} at start; OMP/OPENBLAS threads 1; "
          f"date {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print("targets: " + "; ".join(f"{k}: {v}" for k, v in TARGETS.items())
          + f"; anchor: the original's one-shot pushing solve {ORIGINAL_PUSHING_S} s\n")
    if args.build_horizons:
        build_scaling(args.build_horizons)
        return
    if args.solvers:
        print(f"median of {args.repeat} alternating runs per variant; speed-up = IPOPT's median step / the variant's\n")
        print("| example | solver | construction s | solver build ms | builds in the loop | step 1 ms | median ms "
              "| p95 ms | max ms | CPU ms (median) | in solver ms (median) | speed-up (median) | speed-up (CPU) "
              "| p95 / IPOPT's | iterations median / max | fallbacks | tracking error |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for name in args.example:
            run_solvers(name, args.duration, args.repeat)
        print(f"\nload average at the end: {' '.join(f'{v:.1f}' for v in os.getloadavg())}")
        return
    print("| example | controller | median ms | p95 ms | max ms | CPU ms/step (median) | iterations median / max "
          "| fallbacks | tracking error | overhead outside IPOPT |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.example:
        run(name, args.duration, not args.no_rebuild)
    print(f"\nload average at the end: {' '.join(f'{v:.1f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
