"""Benchmark: how long the CLI's figures take per bundled example, this tree beside an earlier commit.

Usage: ``python bench/bench_plots.py [--before REF] [--after REF] [--examples a,b,...] [--coarse] [--repeats 3]
[--out FILE]``.

For every example, each tree (``git archive`` of ``--before``, default ``main``, and of ``--after``, default the
working tree) runs in its own Python process: it solves the example once (untimed), then writes the figures
``--repeats`` times into a scratch folder exactly as ``pyrobocop solve`` does (``cli.output.write_plots``): PNGs only,
and PNGs plus animations (``gif=True``, where the tree has that switch; before it, the examples wrote their GIFs
always). Wall and CPU seconds are medians;
the per-frame cost is (with − without animation) / frames. Both trees are measured in the same run, one example
after the other, so machine load affects both alike.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _worker(name: str, coarse: bool, repeats: int) -> dict:
    """Run inside a tree's process: solve ``name`` once, then time the figures."""
    from PIL import Image

    from pyrobocop.cli import main as cli  # names ``cli.main`` imports: older trees defined them there
    from pyrobocop.examples.registry import get_example

    example = get_example(name)
    kwargs = dict(example.coarse) if coarse else {}
    problem, solution = cli.solve_example(example, kwargs, scheme=None, verbose=False)
    if problem is None and example.plots is not None:
        problem = example.factory(**kwargs)
    has_switch = "gif" in inspect.signature(cli.write_plots).parameters
    result: dict = {"example": name, "success": bool(solution.success), "has_gif_switch": has_switch}
    modes = {"png": {"gif": False}, "png+gif": {"gif": True}} if has_switch else {"as written": {}}
    for label, extra in modes.items():
        wall, cpu = [], []
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp)
                w0, c0 = time.perf_counter(), time.process_time()
                with open(os.devnull, "w") as sink:
                    stdout, sys.stdout = sys.stdout, sink
                    try:
                        written = cli.write_plots(solution, example, problem, out, **extra)
                    finally:
                        sys.stdout = stdout
                wall.append(time.perf_counter() - w0)
                cpu.append(time.process_time() - c0)
                gifs = [p for p in written if Path(p).suffix == ".gif"]
                frames = sum(Image.open(p).n_frames for p in gifs)
        result[label] = {"wall": statistics.median(wall), "cpu": statistics.median(cpu), "files": len(written),
                         "frames": frames}
    return result


def _run(tree: Path, name: str, coarse: bool, repeats: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1"}
    args = [sys.executable, str(Path(__file__).resolve()), "--worker", name, "--repeats", str(repeats)]
    done = subprocess.run(args + (["--coarse"] if coarse else []), env=env, capture_output=True, text=True,
                          cwd=tempfile.gettempdir())
    if done.returncode != 0:
        return {"example": name, "error": done.stderr.strip().splitlines()[-1] if done.stderr else "failed"}
    return json.loads(done.stdout.strip().splitlines()[-1])


def _extract(ref: str, into: Path) -> Path:
    """The package of commit ``ref`` in ``into`` (``git archive``), to import it beside the other tree."""
    into.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "pyrobocop"], check=True,
                             capture_output=True).stdout
    tar_path = into / "before.tar"
    tar_path.write_bytes(archive)
    with tarfile.open(tar_path) as tar:
        tar.extractall(into, filter="data")
    return into


def _fmt(m: dict | None, key: str = "wall") -> str:
    return "—" if not m else f"{m[key]:.2f}"


def report(rows: list[tuple[dict, dict]], args: argparse.Namespace, seconds: float) -> str:
    coarse, repeats = args.coarse, args.repeats
    after = f" --after {args.after}" if args.after else ""
    lines = [f"Produced by `python bench/bench_plots.py --before {args.before}{after}{' --coarse' if coarse else ''} "
             f"--repeats {repeats}` ({'coarse' if coarse else 'default'} grids; medians of {repeats}; the shared "
             "2-core machine was loaded by other jobs, so CPU seconds are the steadier numbers).", "",
             "| example | before: PNGs, wall s (CPU s) | before: figures as written (with `--gif` where it has the "
             "switch), wall s (CPU s) | GIF frames before | after: PNGs, wall s (CPU s) "
             "| after: PNGs + GIF, wall s (CPU s) | GIF frames after | after: s per GIF frame (CPU) | speed-up, "
             "PNGs (CPU) | speed-up (before / after with GIF, CPU) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for before, after in rows:
        name = after.get("example") or before.get("example")
        if "error" in after:
            lines.append(f"| {name} | | | | error: {after['error']} | | | | | |")
            continue
        b = before.get("as written") or before.get("png+gif")  # a tree with the GIF switch: everything it draws
        b_png = before.get("png")
        png, full = after["png"], after["png+gif"]
        frames = full["frames"]
        per_frame = f"{(full['cpu'] - png['cpu']) / frames:.3f}" if frames else "—"
        speed = f"{b['cpu'] / full['cpu']:.1f}×" if b else "—"
        speed_png = f"{b_png['cpu'] / png['cpu']:.1f}×" if b_png else "—"
        lines.append(f"| {name} | {_fmt(b_png)} ({_fmt(b_png, 'cpu')}) | {_fmt(b)} ({_fmt(b, 'cpu')}) "
                     f"| {b['frames'] if b else '—'} | {_fmt(png)} ({_fmt(png, 'cpu')}) "
                     f"| {_fmt(full)} ({_fmt(full, 'cpu')}) | {frames or '—'} | {per_frame} "
                     f"| {speed_png} | {speed} |")
    lines += ["", f"(benchmark took {seconds:.0f} s)"]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", metavar="NAME", help=argparse.SUPPRESS)
    parser.add_argument("--before", default="main", metavar="REF", help="the commit to compare with (git ref)")
    parser.add_argument("--after", metavar="REF", help="the commit measured against it (default: the working tree)")
    parser.add_argument("--examples", help="comma-separated example names (default: every bundled example)")
    parser.add_argument("--coarse", action="store_true", help="the examples' small test grids")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, help="also write the markdown table to this file")
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(_worker(args.worker, args.coarse, args.repeats)))
        return
    sys.path.insert(0, str(ROOT))
    from pyrobocop.examples.registry import all_examples

    names = args.examples.split(",") if args.examples else list(all_examples())
    start = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        before = _extract(args.before, Path(tmp) / "before")
        after = _extract(args.after, Path(tmp) / "after") if args.after else ROOT
        for name in names:
            print(f"{name} ...", file=sys.stderr, flush=True)
            rows.append((_run(before, name, args.coarse, args.repeats), _run(after, name, args.coarse, args.repeats)))
    text = report(rows, args, time.perf_counter() - start)
    print(text)
    if args.out:
        args.out.write_text(text + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
