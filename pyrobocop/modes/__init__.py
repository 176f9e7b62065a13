"""Mode sequences: phases with their own dynamics and unknown durations, and enumeration of sequences."""

from .enumerate import EnumerationResult, SequenceResult, enumerate_mode_sequences
from .results import ModeSequenceSolution, ModeTrajectory, split_by_mode
from .sequence import ModeSequenceProblem
from .solve import solve_mode_sequence
from .spec import Mode, ModeSequence

__all__ = [
    "EnumerationResult", "Mode", "ModeSequence", "ModeSequenceProblem", "ModeSequenceSolution", "ModeTrajectory",
    "SequenceResult", "enumerate_mode_sequences", "solve_mode_sequence", "split_by_mode",
]
