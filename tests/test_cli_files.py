"""Untrusted files and the command line: writes that never follow links, bounded and checked solution files,
strict JSON, escaped names, exit codes (2 bad input, 130 interrupted). ``show``: test_cli_show.py; messages:
test_cli_messages.py."""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

import pyrobocop
from pyrobocop.cli import examples as cli_examples
from pyrobocop.cli import main as cli
from pyrobocop.errors import SolutionFileError
from pyrobocop.examples.registry import Example
from pyrobocop.results import files
from pyrobocop.results.solution import Solution

from .test_cli import TOY_EXAMPLES, Decay


def _weird_name_problem():
    """A Decay whose class name holds an ANSI colour escape and malformed mathtext."""
    return type("\x1b[31mRed$\\frac{1}{$Decay\x1b[0m", (Decay,), {})(T=5)


class Interrupting(Decay):
    """Ctrl-C arriving inside the solve: the objective raises KeyboardInterrupt when it is traced."""

    def objective(self, t, x, xdot, y, u, params):
        raise KeyboardInterrupt


def _nan_run(T: int = 5):
    sol = pyrobocop.solve(Decay(T))
    return dataclasses.replace(sol, objective=float("nan"), max_violation=float("inf"),
                               report={"spread": [1.0, float("-inf")], "note": "non-finite numbers"})


def _recorded_plot(solution, problem, out_dir):
    assert isinstance(problem, Decay) and problem.T == 4  # rebuilt from the recorded arguments
    return [files.write_bytes(Path(out_dir) / "extra.png", b"extra")]


EXAMPLES = {
    **TOY_EXAMPLES,
    "weird": Example(name="weird", description="A problem name with escapes.", factory=_weird_name_problem),
    "interrupt": Example(name="interrupt", description="Interrupted.", factory=Interrupting),
    "nan": Example(name="nan", description="Non-finite numbers.", factory=Decay, run=_nan_run, coarse={"T": 4}),
    "recorded": Example(name="recorded", description="Example plots.", factory=Decay, plots=_recorded_plot,
                        coarse={"T": 4}),
    "fixed": Example(name="fixed", description="One scheme only.", factory=Decay, fixed_scheme="data from Euler"),
    # requires a distribution that exists nowhere: the lookup the CLI makes is the real one (test_cli_messages.py)
    "absent": Example(name="absent", description="Needs what is not installed.", factory=Decay, coarse={"T": 4},
                      requires=("pyrobocop-test-absent-distribution",)),
}


@pytest.fixture
def toys(monkeypatch):
    for module in (cli, cli_examples):  # the listing and the example lookup
        monkeypatch.setattr(module, "all_examples", lambda: dict(EXAMPLES))


def _solve(out: Path, *extra: str, name: str = "decay") -> int:
    return cli.main(["solve", name, "--coarse", "--quiet", "--out", str(out), *extra])


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    """A real solution file (Decay, T = 6)."""
    return pyrobocop.solve(Decay(6)).save(tmp_path_factory.mktemp("saved") / "solution.npz")


# ---- writes ----------------------------------------------------------------------------------------------------
def test_solve_and_show_never_write_through_planted_links(toys, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    victims = {}
    for name in ("solution.npz", "summary.json", "states.png", "show/states.png", "show/controls.png"):
        victim = tmp_path / f"victim-{name.replace('/', '-')}"
        victim.write_text("precious")
        (out / name).parent.mkdir(exist_ok=True)
        (out / name).symlink_to(victim)
        victims[name] = victim
    assert _solve(out) == 0
    assert cli.main(["show", str(out)]) == 0
    for name, victim in victims.items():
        assert victim.read_text() == "precious", name
        assert not (out / name).is_symlink() and (out / name).stat().st_size > 100, name
    assert Solution.load(out / "solution.npz").success
    assert not [p for p in out.rglob(".*.tmp")]  # no temporary files left behind


def test_output_directory_that_is_a_link_is_refused(toys, tmp_path, capsys):
    target = tmp_path / "elsewhere"
    target.mkdir()
    (tmp_path / "link").symlink_to(target)
    assert _solve(tmp_path / "link") == 2
    err = capsys.readouterr().err
    assert "symbolic link" in err and "Traceback" not in err
    assert list(target.iterdir()) == []


def test_a_failed_write_leaves_the_old_file_whole(tmp_path):
    path = files.write_bytes(tmp_path / "a.png", b"old")
    with pytest.raises(RuntimeError), files.replacing(path) as handle:
        handle.write(b"half of the new")
        raise RuntimeError("disk full")
    assert path.read_bytes() == b"old" and sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]


@pytest.mark.parametrize("kind", ["file", "under-a-file"])
def test_unusable_out_fails_before_solving(toys, tmp_path, capsys, kind):
    blocker = tmp_path / "taken"
    blocker.write_text("not a directory")
    out = blocker if kind == "file" else blocker / "sub"
    assert cli.main(["solve", "decay", "--coarse", "--out", str(out)]) == 2  # not --quiet: IPOPT would print
    captured = capsys.readouterr()
    assert "OutputPathError" in captured.err and str(out) in captured.err and "Traceback" not in captured.err
    assert captured.out == ""  # no IPOPT log, no summary: nothing was solved
    assert blocker.read_text() == "not a directory"


# ---- strict JSON -----------------------------------------------------------------------------------------------
def _strict(text: str):
    def refuse(token):
        raise ValueError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


def test_summary_json_is_strict_json_with_null_for_non_finite(toys, tmp_path):
    assert _solve(tmp_path, "--no-plots", name="nan") == 0
    meta = _strict((tmp_path / "summary.json").read_text())
    assert meta["objective"] is None and meta["max_violation"] is None
    assert meta["report"]["spread"] == [1.0, None]
    back = Solution.load(tmp_path / "solution.npz")  # the .npz keeps the numbers themselves
    assert math.isnan(back.objective) and back.max_violation == math.inf


def test_json_safe_converts_numpy_and_refuses_unknown_objects():
    assert files.json_safe({"a": np.float64(np.nan), "b": np.arange(2), 3: (np.int64(1), Path("p"))}) == {
        "a": None, "b": [0, 1], "3": [1, "p"]}
    with pytest.raises(TypeError, match="object"):
        files.json_safe({"x": object()})


# ---- names from user code --------------------------------------------------------------------------------------
def test_names_with_escapes_and_mathtext_are_printed_and_drawn_literally(toys, tmp_path, capsys):
    assert _solve(tmp_path, name="weird") == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\\x1b[31mRed$\\frac{1}{$Decay\\x1b[0m" in out
    assert (tmp_path / "states.png").stat().st_size > 1000


# ---- Ctrl-C ----------------------------------------------------------------------------------------------------
def test_interrupted_solve_exits_130_and_writes_nothing(toys, tmp_path, capsys):
    assert _solve(tmp_path / "out", name="interrupt") == 130
    assert "interrupted" in capsys.readouterr().err
    assert list((tmp_path / "out").iterdir()) == []


def test_ctrl_c_during_a_real_solve_exits_130_and_writes_nothing(tmp_path):
    """A real SIGINT to ``pyrobocop solve pushing_obstacles`` once IPOPT is iterating (its log is on stdout; several
    seconds of iterations, so the signal arrives before the solve ends)."""
    from .test_interrupts import interrupted_cli

    out = tmp_path / "out"
    returncode, stdout, stderr = interrupted_cli("solve", "pushing_obstacles", "--out", str(out))
    assert returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    assert "SOLVE_SUCCEEDED" not in stdout and list(out.iterdir()) == []


# ---- reading solution files ------------------------------------------------------------------------------------
def _members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as archive:
        return {info.filename: archive.read(info) for info in archive.infolist()}


def _rewrite(src: Path, dst: Path, **replace) -> Path:
    """A copy of ``src`` with some members replaced (numpy arrays or raw .npy bytes)."""
    members = _members(src)
    for name, value in replace.items():
        if isinstance(value, bytes):
            members[f"{name}.npy"] = value
        else:
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.asarray(value), allow_pickle=True)
            members[f"{name}.npy"] = buffer.getvalue()
    with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return dst


def _metadata(path: Path) -> dict:
    with np.load(path) as data:
        return json.loads(str(data["metadata"]))


def test_crafted_half_megabyte_file_does_not_allocate_half_a_gigabyte(saved, tmp_path):
    """x declared as 512 MiB of zeros compresses to about 0.5 MB; it is refused from its header."""
    bomb = tmp_path / "bomb.npz"
    shape = (2**23, 8)  # 2^26 float64 = 512 MiB
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in _members(saved).items():
            if name != "x.npy":
                archive.writestr(name, data)
        with archive.open("x.npy", "w", force_zip64=True) as member:
            np.lib.format.write_array_header_1_0(member, {"descr": "<f8", "fortran_order": False, "shape": shape})
            chunk = bytes(2**22)
            for _ in range(128):
                member.write(chunk)
    assert bomb.stat().st_size < 1.2e6
    tracemalloc.start()
    try:
        with pytest.raises(SolutionFileError, match="'x' has T\\+1 = 8388608"):
            Solution.load(bomb)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 5e6


def test_consistent_shapes_are_still_bounded_in_total(saved):
    with pytest.raises(SolutionFileError, match="above the bound"):
        Solution.load(saved, max_bytes=1000)


def test_header_that_lies_about_its_data_is_refused(saved, tmp_path):
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, {"descr": "<f8", "fortran_order": False, "shape": (2**30,)})
    lying = _rewrite(saved, tmp_path / "lying.npz", p=buffer.getvalue() + bytes(64))
    with pytest.raises(SolutionFileError, match="'p' declares shape"):
        Solution.load(lying)


@pytest.mark.parametrize(("change", "message"), [
    ({"x": np.zeros((5, 1))}, "'x' has T\\+1 = 5"),
    ({"u": np.zeros((6, 1))}, "'u' has shape \\(6, 1\\); expected 3 axes"),
    ({"p": np.array([object()])}, "dtype object"),
    ({"times": np.linspace(1, 0, 7)}, "strictly increasing"),
    ({"z": np.zeros(3), "lam_z": np.zeros(3)}, "n_variables"),
    ({"metadata": np.array("{not json")}, "not JSON"),
])
def test_inconsistent_files_are_refused(saved, tmp_path, change, message):
    with pytest.raises(SolutionFileError, match=message):
        Solution.load(_rewrite(saved, tmp_path / "bad.npz", **change))


@pytest.mark.parametrize(("key", "value", "message"), [
    ("success", False, "success = False but status SOLVE_SUCCEEDED"),
    ("status", "NO_SUCH_STATUS", "KeyError"),
    ("iterations", "6", "iterations is '6'"),
    ("stats", {"n_variables": 1}, "TypeError"),
    ("schema_version", 99, "schema version 99"),
])
def test_inconsistent_metadata_is_refused(saved, tmp_path, key, value, message):
    meta = {**_metadata(saved), key: value}
    with pytest.raises(SolutionFileError, match=message):
        Solution.load(_rewrite(saved, tmp_path / "bad.npz", metadata=np.array(json.dumps(meta))))


def test_version_1_files_without_physical_times_still_load(saved, tmp_path):
    members = _members(saved)
    meta = _metadata(saved)
    for key in ("names", "units", "added", "initial_time", "final_time"):
        del meta[key]
    meta["schema_version"] = 1
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.array(json.dumps(meta)))
    members["metadata.npy"] = buffer.getvalue()
    path = tmp_path / "v1.npz"
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            if name not in ("physical_times.npy", "physical_collocation_times.npy"):
                archive.writestr(name, data)
    back = Solution.load(path)
    np.testing.assert_array_equal(back.physical_times, back.times)
    assert back.names["x"] == ["x[0]"]


def test_names_that_do_not_fit_the_arrays_are_refused(saved, tmp_path):
    meta = {**_metadata(saved), "names": {"x": ["a", "b"], "y": [], "u": ["u"], "p": []}}
    with pytest.raises(SolutionFileError, match="names do not give one string per variable"):
        Solution.load(_rewrite(saved, tmp_path / "bad.npz", metadata=np.array(json.dumps(meta))))


def test_missing_array_is_refused(saved, tmp_path):
    members = _members(saved)
    del members["lam_g.npy"]
    path = tmp_path / "missing.npz"
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    with pytest.raises(SolutionFileError, match="missing arrays lam_g"):
        Solution.load(path)


def test_a_header_the_tokenizer_cannot_read_is_refused(saved, tmp_path):
    """A flipped bit can turn a member's header dict into text numpy's parser cannot tokenize (an unclosed
    bracket: ``tokenize.TokenError``), which must be refused like any other damage."""
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.zeros(7))
    header = buffer.getvalue()
    broken = header.replace(b"}", b"(", 1)
    with pytest.raises(SolutionFileError, match="damaged or not a pyrobocop solution file"):
        Solution.load(_rewrite(saved, tmp_path / "bad.npz", times=broken))


def test_truncated_and_bit_flipped_files_raise_one_error_type(saved, tmp_path):
    data = saved.read_bytes()
    rng = np.random.default_rng(0)
    damaged = [data[:n] for n in (0, 10, 100, len(data) // 2, len(data) - 30)]
    for pos in rng.integers(0, len(data), 60):
        flipped = bytearray(data)
        flipped[pos] ^= 1 << int(rng.integers(8))
        damaged.append(bytes(flipped))
    refused = 0
    for i, content in enumerate(damaged):
        path = tmp_path / f"damaged{i}.npz"
        path.write_bytes(content)
        try:
            Solution.load(path)
        except SolutionFileError:
            refused += 1
    assert refused >= len(damaged) // 2  # flips in zip padding or timestamps may be harmless; nothing else escapes


@pytest.mark.parametrize("damage", ["truncated", "flipped"])
def test_damaged_file_through_the_cli_is_one_line_and_exit_2(saved, tmp_path, capsys, damage):
    data = bytearray(saved.read_bytes())
    if damage == "truncated":
        data = data[: len(data) // 2]
    else:
        with zipfile.ZipFile(saved) as archive:
            info = archive.getinfo("x.npy")
        start = info.header_offset + 30 + len(info.filename) + int.from_bytes(data[info.header_offset + 28:][:2],
                                                                              "little")
        data[start + info.compress_size // 2] ^= 0xFF  # inside x's compressed data
    path = tmp_path / "solution.npz"
    path.write_bytes(bytes(data))
    assert cli.main(["show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pyrobocop: SolutionFileError: ") and str(path) in err


def test_atomic_write_creates_files_with_the_umask_mode(tmp_path):
    previous = os.umask(0o022)
    try:
        path = files.write_bytes(tmp_path / "f.png", b"x")
    finally:
        os.umask(previous)
    assert path.stat().st_mode & 0o777 == 0o644


def test_every_writer_goes_through_the_atomic_helpers():
    """Output files are written by ``results.files.replacing`` (``viz.figure.save_figure`` / ``save_gif``,
    ``files.write_json`` / ``write_bytes``, ``Solution.save``): a direct ``savefig(path)`` or ``write_text`` would
    follow a planted link and leave half-written files."""
    import re

    package = Path(pyrobocop.__file__).parent
    direct = re.compile(r"\.savefig\(|\.write_text\(|\bopen\([^)]*['\"][wax]b?['\"]|np\.savez\w*\((?!handle|buffer)"
                        r"|\.save\(\s*(str\()?path")
    allowed = {package / "results" / "files.py", package / "viz" / "figure.py"}
    offenders = [f"{path.relative_to(package)}:{number}: {line.strip()}"
                 for path in sorted(package.rglob("*.py")) if path not in allowed
                 for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
                 if direct.search(line.split("#")[0]) and not line.lstrip().startswith(('"', "'", "``"))]
    assert not offenders, "write through pyrobocop.viz.figure.save_figure / save_gif or pyrobocop.results.files:\n" \
        + "\n".join(offenders)
