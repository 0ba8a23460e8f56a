"""The .pyi type stubs of the package agree with the modules they describe.

For every stub apprentice/X.pyi: every public name of apprentice.X (its
__all__, else its public names defined in apprentice) is in the stub; every
function and method of the stub exists at run time with the same parameter
names and kinds (positional, keyword-only, *args, **kwargs); every public
method of a class is in the stub (in the class or a stub base); a class's stub
bases are among its run-time bases. Extension callables (pybind11) are
compared through the signature line of their docstring. Debian's mypy is not
installed, so stubtest is not used; this is its core check.
"""

import ast
import importlib
import inspect
import re

import pytest

from conftest import REPO

STUB_DIR = REPO / "bindings" / "python" / "apprentice"
STUBS = sorted(STUB_DIR.glob("*.pyi"))


def module_name(stub):
    return "apprentice" if stub.stem == "__init__" else f"apprentice.{stub.stem}"


def stub_params(fn):
    """[(name, kind)] of an ast function, kinds as inspect's names."""
    a = fn.args
    out = [(p.arg, "POSITIONAL_ONLY") for p in a.posonlyargs]
    out += [(p.arg, "POSITIONAL_OR_KEYWORD") for p in a.args]
    if a.vararg:
        out.append((a.vararg.arg, "VAR_POSITIONAL"))
    out += [(p.arg, "KEYWORD_ONLY") for p in a.kwonlyargs]
    if a.kwarg:
        out.append((a.kwarg.arg, "VAR_KEYWORD"))
    return out


def runtime_params(obj):
    """The same for a run-time callable (pybind11's: from its docstring's first line)."""
    try:
        sig = inspect.signature(obj)
        return [(p.name, p.kind.name) for p in sig.parameters.values()]
    except (ValueError, TypeError):
        first = (obj.__doc__ or "").splitlines()[0]
        m = re.match(r"\w+\((.*)\) ->", first)
        assert m, f"no signature line in the docstring of {obj!r}"
        names = [p.split(":")[0].strip() for p in split_top_level(m.group(1)) if p]
        # pybind11 writes keyword-only parameters (py::kw_only) after a bare "*".
        kind, out = "POSITIONAL_OR_KEYWORD", []
        for n in names:
            if n == "*":
                kind = "KEYWORD_ONLY"
            else:
                out.append((n, kind))
        return out


def split_top_level(text):
    """The comma-separated items of a signature, commas inside brackets kept."""
    items, depth, start = [], 0, 0
    for i, c in enumerate(text):
        if c in "[(":
            depth += 1
        elif c in "])":
            depth -= 1
        if c == "," and depth == 0:
            items.append(text[start:i].strip())
            start = i + 1
    items.append(text[start:].strip())
    return items


def stub_classes(tree):
    return {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}


def class_members(cls, classes):
    """{name: ast node} of a stub class and its stub bases."""
    out = {}
    for base in cls.bases:
        if isinstance(base, ast.Name) and base.id in classes:
            out.update(class_members(classes[base.id], classes))
    for n in cls.body:
        if isinstance(n, ast.FunctionDef):
            out.setdefault(n.name, n) if any(
                isinstance(d, ast.Attribute) and d.attr == "setter" for d in n.decorator_list
            ) else out.__setitem__(n.name, n)
        elif isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name):
            out[n.target.id] = n
    return out


def public_names(module):
    if hasattr(module, "__all__"):
        return list(module.__all__)
    return [n for n, v in vars(module).items()
            if not n.startswith("_") and not inspect.ismodule(v)
            and getattr(v, "__module__", module.__name__).startswith("apprentice")]


def top_level(tree):
    names = {}
    for n in tree.body:
        if isinstance(n, (ast.ClassDef, ast.FunctionDef)):
            names[n.name] = n
        elif isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name):
            names[n.target.id] = n
        elif isinstance(n, ast.Assign):
            for t in n.targets:
                if isinstance(t, ast.Name):
                    names[t.id] = n
        elif isinstance(n, ast.ImportFrom) and n.module == "apprentice":
            # "from apprentice import hmm as hmm": a re-exported submodule.
            for a in n.names:
                if a.asname == a.name:
                    names[a.name] = n
    return names


def test_every_module_with_stubs_is_covered():
    assert {s.stem for s in STUBS} >= {"__init__", "hmm"}


@pytest.mark.parametrize("stub", STUBS, ids=lambda s: s.name)
def test_stub_matches_module(stub):
    module = importlib.import_module(module_name(stub))
    tree = ast.parse(stub.read_text())
    names = top_level(tree)
    classes = stub_classes(tree)
    problems = []
    for name in public_names(module):
        if name not in names:
            problems.append(f"{name}: public in {module.__name__}, missing from the stub")
    for name, node in names.items():
        if name.startswith("_") and name not in vars(module):
            continue  # A stub-only helper (type alias or shared base).
        if name not in vars(module):
            problems.append(f"{name}: in the stub, missing from {module.__name__}")
            continue
        obj = getattr(module, name)
        if isinstance(node, ast.FunctionDef):
            if stub_params(node) != runtime_params(obj):
                problems.append(f"{name}: stub {stub_params(node)} != {runtime_params(obj)}")
        elif isinstance(node, ast.ClassDef):
            problems += check_class(obj, node, classes)
    assert not problems, "\n".join(problems)


def check_class(cls, node, classes):
    problems = []
    members = class_members(node, classes)
    mro_names = {c.__name__ for c in cls.__mro__}
    for base in node.bases:
        if isinstance(base, ast.Name) and base.id not in mro_names:
            problems.append(f"{cls.__name__}: stub base {base.id} is not a run-time base")
    # Public methods and properties defined by apprentice (not inherited from builtins).
    for klass in cls.__mro__:
        if not klass.__module__.startswith("apprentice"):
            continue
        for name, value in vars(klass).items():
            if name.startswith("_") and name != "__init__":
                continue
            if callable(value) or isinstance(value, (property, staticmethod, classmethod)):
                if name not in members:
                    problems.append(f"{cls.__name__}.{name}: missing from the stub")
    for name, m in members.items():
        if not isinstance(m, ast.FunctionDef):
            continue
        value = inspect.getattr_static(cls, name, None)
        if value is None:
            problems.append(f"{cls.__name__}.{name}: in the stub, missing at run time")
        elif isinstance(value, property):
            if not any(isinstance(d, (ast.Name, ast.Attribute)) for d in m.decorator_list):
                problems.append(f"{cls.__name__}.{name}: a property, not a method in the stub")
        elif callable(value) and name != "__init__" or (name == "__init__" and
                                                        "__init__" in vars(cls)):
            if stub_params(m) != runtime_params(getattr(cls, name)):
                problems.append(f"{cls.__name__}.{name}: stub {stub_params(m)} != "
                                f"{runtime_params(getattr(cls, name))}")
    return problems


def test_extension_signatures_are_read_from_their_docstrings():
    # The path that stubs of pybind11 callables take (inspect cannot read them).
    from apprentice._apprentice import hmm as engine

    assert [name for name, _ in runtime_params(engine.score_sequences)] == ["model", "X",
                                                                            "lengths"]
    assert len(runtime_params(engine.fit)) == 9
