"""The ``pyrobocop`` command (``pyrobocop.cli.main:main``); its Python face is the package's public API."""

__all__: list[str] = []
