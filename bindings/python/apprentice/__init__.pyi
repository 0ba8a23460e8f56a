from apprentice import dataset as dataset
from apprentice import features as features
from apprentice import hmm as hmm
from apprentice import models as models
from apprentice import pbd as pbd
from apprentice import recognition as recognition

__version__: str
git_commit: str

class Error(RuntimeError): ...

class InputError(Error, ValueError):
    file: str | None
    line: int | None
    column: int | None
    json_pointer: str | None

class UsageError(Error, ValueError): ...
class IoError(Error, OSError): ...
