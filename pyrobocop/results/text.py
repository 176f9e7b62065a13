"""Names from user code (problem names, labels, report text) shown to people: safe for terminals and figures.

A problem name is arbitrary text. Printed raw, ANSI escape sequences in it recolour or rewrite the terminal;
drawn raw, matplotlib reads ``$...$`` as mathtext, and a malformed formula makes ``savefig`` raise.
"""

from __future__ import annotations


def terminal_text(text: str) -> str:
    """``text`` with control characters (ESC, CR, BEL, C1 controls, ...) spelt as Python escapes (``\\x1b``);
    newlines and tabs are kept."""
    return "".join(ch if ch.isprintable() or ch in "\n\t" else ascii(ch)[1:-1] for ch in text)


def figure_text(text: str) -> str:
    """``text`` for a matplotlib title or label: control characters escaped and every ``$`` escaped, so it is
    drawn literally and never parsed as mathtext (backslashes outside ``$...$`` are literal already)."""
    return terminal_text(text).replace("$", r"\$")
