"""The results the documentation quotes are what the code gives today: every block ``docs/make_numbers.py`` writes
is recomputed and compared with the page (iterations within a few per cent, other numbers to the digits shown,
statuses and text exactly)."""

from __future__ import annotations

import importlib.util
import logging
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("make_numbers", ROOT / "docs" / "make_numbers.py")
make_numbers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_numbers)

NUMBER = re.compile(r"^-?\d+(\.\d+)?(e[-+]?\d+)?$")


def _on_pages() -> dict[str, str]:
    found: dict[str, str] = {}
    for text in make_numbers.pages().values():
        found.update(make_numbers.blocks_in(text))
    return found


def test_every_block_on_a_page_has_a_generator_and_back():
    assert set(_on_pages()) == set(make_numbers.BLOCKS)


def _same(shown: str, computed: str) -> bool:
    """One cell: numbers to the digits shown (iterations within 5 % or 3), anything else exactly."""
    words_a, words_b = shown.split(), computed.split()
    if len(words_a) != len(words_b):
        return False
    for a, b in zip(words_a, words_b):
        a, b = a.strip("(),%"), b.strip("(),%")
        if NUMBER.match(a) and NUMBER.match(b):
            x, y = float(a), float(b)
            if "." not in a and "e" not in a:  # an integer: an iteration count
                if abs(x - y) > max(3.0, 0.05 * abs(x)):
                    return False
            elif abs(x - y) > 1.5 * 10.0 ** -len(a.split(".")[1].split("e")[0]) * (10.0 ** int(a.split("e")[1])
                                                                                  if "e" in a else 1.0):
                return False
        elif a != b:
            return False
    return True


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(make_numbers.BLOCKS))
def test_the_page_says_what_the_code_gives(name):
    logging.disable(logging.INFO)
    try:
        computed = make_numbers.BLOCKS[name]()
    finally:
        logging.disable(logging.NOTSET)
    shown = _on_pages()[name]
    rows_shown, rows_computed = shown.strip().splitlines(), computed.strip().splitlines()
    assert len(rows_shown) == len(rows_computed), (shown, computed)
    for row_shown, row_computed in zip(rows_shown, rows_computed):
        cells_shown, cells_computed = row_shown.split("|"), row_computed.split("|")
        assert len(cells_shown) == len(cells_computed), (row_shown, row_computed)
        for a, b in zip(cells_shown, cells_computed):
            assert _same(a.strip(), b.strip()), f"{name}: the page says {a.strip()!r}, the code gives {b.strip()!r}"


def test_the_comparison_catches_a_stale_page():
    assert _same("205", "207") and not _same("205", "117")
    assert _same("10.849882", "10.849883") and not _same("10.849882", "10.876414")
    assert _same("3.0e-08", "3.1e-08") and not _same("3.0e-08", "6.0e-08")
    assert not _same("SOLVE_SUCCEEDED", "COMPLEMENTARITY_VIOLATED")
