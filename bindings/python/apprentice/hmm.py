"""hmmlearn-compatible hidden Markov models over apprentice's C++ engine."""

from apprentice._apprentice import hmm as _engine  # noqa: F401
