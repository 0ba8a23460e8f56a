from typing import Any, Sequence

class RecogniseOptions:
    threshold: float
    window: int
    polynomial_order: int
    location_rule: str
    def __init__(self, *, threshold: float = 0.3, window: int = 4, polynomial_order: int = 0,
                 location_rule: str = "dwell") -> None: ...

def generate(out: str, *, subjects: int = 4, demos_per_operation: int = 40,
             processes_per_object: int = 40, repetitions: int = 5, seed: int = 1,
             objects: Sequence[str] = []) -> dict[str, int]: ...
def train(root: str, *, objects: Sequence[str] = [], optimise: bool = True, order: int = 2,
          threads: int = 0, recognise: RecogniseOptions = ...,
          command_line: str = "") -> dict[str, dict[str, Any]]: ...
def segment(root: str, object: str, folder: str, *,
            recognise: RecogniseOptions = ...) -> list[dict[str, Any]]: ...
def classify(root: str, object: str, folders: Sequence[str], *,
             recognise: RecogniseOptions = ..., plan: str = "") -> dict[str, Any]: ...
def evaluate(root: str, *, protocol: str = "seed", threads: int = 0,
             recognise: RecogniseOptions = ..., command_line: str = "") -> dict[str, Any]: ...
