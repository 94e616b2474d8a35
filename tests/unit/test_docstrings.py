"""numpydoc sections on every public function (issue 13 item 7): a public function or method
that takes arguments names each in a ``Parameters`` section, and one that returns a value has
a ``Returns`` (or ``Yields``) section. Public: module-level, or a method of a module-level
class, neither named with a leading underscore; properties and dunders are left out (their
docstring is the attribute's). A method a ``Protocol`` class of the same module declares is
documented once, on the protocol (the contract; an implementation's own docstring notes only
what differs). Read with ``ast``, so nothing is imported."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: The packages held to the rule: every one of the project's.
PACKAGES = ("analysis", "silo_io", "dem", "silo")


def _public(tree: ast.Module):
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            yield node.name, node
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for sub in node.body:
                if isinstance(sub, ast.FunctionDef):
                    yield f"{node.name}.{sub.name}", sub


def _returns_value(f: ast.FunctionDef) -> bool:
    stack = list(f.body)
    while stack:  # the function's own returns, not those of a nested function
        n = stack.pop()
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            continue
        if isinstance(n, ast.Return) and n.value is not None:
            return True
        if isinstance(n, (ast.Yield, ast.YieldFrom)):
            return True
        stack.extend(ast.iter_child_nodes(n))
    return False


def _section(doc: str, title: str) -> str | None:
    m = re.search(rf"^{title}\n-{{{len(title)}}}\n(.*?)(?=^\w[\w ]*\n-+\n|\Z)", doc, re.M | re.S)
    return m.group(1) if m else None


def _documented_names(params: str) -> set[str]:
    """Names an entry line ``a, b : ...`` (or ``a`` alone) documents."""
    names = set()
    for line in params.splitlines():
        if line and not line[0].isspace():
            head = line.split(" : ")[0] if " : " in line else line.strip()
            names |= {n.strip().lstrip("*") for n in head.split(",")}
    return names


def _is_property(decorator: ast.expr) -> bool:
    """``@property``, ``@functools.cached_property`` or ``@cached_property``."""
    name = decorator.attr if isinstance(decorator, ast.Attribute) else getattr(decorator, "id", "")
    return name in ("property", "cached_property")


def _protocol_methods(tree: ast.Module) -> set[str]:
    """Names of the methods the module's ``Protocol`` classes declare."""
    return {
        sub.name
        for node in tree.body
        if isinstance(node, ast.ClassDef)
        and any(isinstance(b, ast.Name) and b.id == "Protocol" for b in node.bases)
        for sub in node.body
        if isinstance(sub, ast.FunctionDef)
    }


def _is_protocol(tree: ast.Module, cls: str) -> bool:
    return any(
        isinstance(n, ast.ClassDef)
        and n.name == cls
        and any(isinstance(b, ast.Name) and b.id == "Protocol" for b in n.bases)
        for n in tree.body
    )


def _problems(path: Path) -> list[str]:
    out = []
    tree = ast.parse(path.read_text())
    declared = _protocol_methods(tree)
    for name, f in _public(tree):
        cls, _, leaf = name.rpartition(".")
        if leaf.startswith("_") or any(_is_property(d) for d in f.decorator_list):
            continue
        if cls and leaf in declared and not _is_protocol(tree, cls):
            continue  # documented on the protocol
        doc = ast.get_docstring(f) or ""
        args = [
            a.arg
            for a in f.args.posonlyargs + f.args.args + f.args.kwonlyargs
            if a.arg not in ("self", "cls")
        ]
        args += [a.arg for a in (f.args.vararg, f.args.kwarg) if a is not None]
        where = f"{path.relative_to(ROOT)}:{f.lineno} {name}"
        if args:
            params = _section(doc, "Parameters")
            if params is None:
                out.append(f"{where}: no Parameters section")
            else:
                missing = set(args) - _documented_names(params)
                if missing:
                    out.append(f"{where}: Parameters lacks {sorted(missing)}")
        if (
            _returns_value(f)
            and _section(doc, "Returns") is None
            and _section(doc, "Yields") is None
        ):
            out.append(f"{where}: no Returns section")
    return out


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_function_has_numpydoc_sections(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    problems = [p for f in files for p in _problems(f)]
    assert not problems, "\n".join(problems)


def test_the_check_can_fail(tmp_path):
    bad = tmp_path / "m.py"
    bad.write_text(
        "def f(a, b):\n"
        '    """Doc.\n\n    Parameters\n    ----------\n    a : x [m]\n    """\n'
        "    return a\n"
    )
    problems = [p.split(": ", 1)[1] for p in _problems_at(bad)]
    assert problems == ["Parameters lacks ['b']", "no Returns section"]


def _problems_at(path: Path) -> list[str]:
    """:func:`_problems` for a file outside the repository (its path shown as is)."""
    global ROOT
    saved, ROOT = ROOT, path.parent
    try:
        return _problems(path)
    finally:
        ROOT = saved
