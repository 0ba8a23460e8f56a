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
