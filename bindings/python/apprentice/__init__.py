"""apprentice: learning manipulation tasks from human demonstrations.

The Python face of the C++ library. Submodules re-export the extension
``apprentice._apprentice`` by area (``apprentice.hmm``: hmmlearn-style HMM
estimators, ...); ``import apprentice`` imports them all, so that
``apprentice.hmm.GaussianHMM`` needs no further import. Errors raised by the
library are the classes below; their message carries the same
``file:line:column`` text as the command line's.
"""

from apprentice._apprentice import (  # noqa: F401
    Error,
    InputError,
    IoError,
    UsageError,
    __version__,
    git_commit,
)

# After the error classes: the submodules import them from here.
from apprentice import dataset, features, hmm, models, pbd, recognition  # noqa: E402

__all__ = ["Error", "InputError", "IoError", "UsageError", "__version__", "git_commit",
           "dataset", "features", "hmm", "models", "pbd", "recognition"]
