"""The package version, in one place: ``pyproject.toml`` reads it (``dynamic = ["version"]``) and so does
``pyrobocop.__version__``."""

__version__ = "0.1.0"
