"""Seed 003's programming-by-demonstration system over an information-system folder."""

from apprentice._apprentice.pbd import RecogniseOptions, classify, evaluate, generate, segment, train

__all__ = ["RecogniseOptions", "classify", "evaluate", "generate", "segment", "train"]
