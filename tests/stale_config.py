"""A module of settings that tests/test_stale_matrix.py's problem reads as ``stale_config.EFFORT`` (a user's
``config.py``); the tests change it and put it back."""

EFFORT = 1.0
