"""Bundled example problems, written in the PyRoboCOP class protocol."""
