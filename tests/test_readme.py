"""The README's example runs and solves."""

import re
from pathlib import Path


def test_readme_example_solves(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the example writes its figures into the working directory
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    code = re.findall(r"```python\n(.*?)```", text, flags=re.S)[0]
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - our own documentation
    sol = namespace["sol"]
    assert sol.success
    assert abs(sol.x[-1, 0] - 3.14159) < 0.05  # swung up
    assert sorted(p.name for p in (tmp_path / "pendulum-figures").iterdir()) == ["controls.png", "states.png"]
