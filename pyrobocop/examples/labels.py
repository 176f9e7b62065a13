"""Names and units of the bundled examples' variables, written once as ``"name [unit]"`` labels."""

from __future__ import annotations

from collections.abc import Mapping, Sequence


def split_label(label: str) -> tuple[str, str]:
    """``"θ [rad]"`` -> ``("θ", "rad")``; a label without brackets has no unit."""
    name, _, rest = label.partition(" [")
    return (name, rest[:-1]) if rest.endswith("]") else (label, "")


class Labelled:
    """Implements ``get_variable_names`` / ``get_variable_units`` from ``labels()`` (default: the class's
    ``LABELS``, a mapping of ``x``, ``y``, ``u``, ``p`` to ``"name [unit]"`` strings)."""

    LABELS: Mapping[str, Sequence[str]] = {}

    def labels(self) -> Mapping[str, Sequence[str]]:
        return self.LABELS

    def get_variable_names(self):
        return {k: [split_label(v)[0] for v in vs] for k, vs in self.labels().items()}

    def get_variable_units(self):
        return {k: [split_label(v)[1] for v in vs] for k, vs in self.labels().items()}
