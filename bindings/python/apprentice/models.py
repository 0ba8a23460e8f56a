"""The engine's own models of every emission kind, with the CLI's model files."""

from apprentice._apprentice import Hhmm, Hmm, Network

__all__ = ["Hhmm", "Hmm", "Network"]
