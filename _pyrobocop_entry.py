"""The ``pyrobocop`` console script's entry point, outside the package: Ctrl-C while the package imports
(``import pyrobocop`` loads CasADi, NumPy and SciPy first, about a second) exits 130 with one line instead of a
traceback, as Ctrl-C during a command does (``pyrobocop.cli.main``)."""

from __future__ import annotations

import sys

#: 128 + SIGINT, what a shell reports for a program stopped by Ctrl-C (``pyrobocop.cli.main.EXIT_INTERRUPTED``)
EXIT_INTERRUPTED = 130


def main() -> int:
    try:
        from pyrobocop.cli.main import main as run
    except KeyboardInterrupt:
        print("pyrobocop: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return run()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
