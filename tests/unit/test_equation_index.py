"""The equation index (issue 13 item 7): docs/equations.md is what the docstrings cite, every
function it lists exists, every equation cited anywhere under analysis/ is listed, and the
citations use one notation (Eq. (3.8), §3.8, Table 3.8)."""

import importlib
import re
from pathlib import Path

from analysis.equations import EQ, ROOT, _expand, index, markdown


def test_docs_equations_md_is_what_the_code_cites():
    assert (ROOT / "docs" / "equations.md").read_text() == markdown(index()), (
        "docs/equations.md is stale: python -m analysis.equations"
    )


def _resolve(name: str):
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ModuleNotFoundError:
            continue
        for attr in parts[k:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(name)


def test_every_listed_function_exists():
    ix = index()
    names = {n for table in (ix.equations, ix.tables) for ns in table.values() for n in ns}
    assert names and all(_resolve(n) is not None for n in names)


def test_every_equation_cited_in_a_docstring_is_listed():
    """Read independently of the index: every docstring node under analysis/ (ast)."""
    import ast

    ix = index()
    cited = set()
    for p in (ROOT / "analysis").rglob("*.py"):
        if p.name == "equations.py":
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef)):
                doc = ast.get_docstring(node) or ""
                cited |= {e for m in EQ.finditer(doc) for e in _expand(m)}
    assert cited and cited - set(ix.equations) == set()


def test_one_notation_no_bare_parenthesised_equation_numbers():
    """'(3.8)' alone meant an equation in one module and a section in another: it is written
    'Eq. (3.8)' or '§3.8' (an equation's own tag inside a LaTeX formula excepted)."""
    bare = re.compile(r"(?<![\w.§(])(?<!\)-)\((\d\.\d{1,2})\)")  # not the end of a range
    hits = []
    for p in (ROOT / "analysis").rglob("*.py"):
        for i, line in enumerate(p.read_text().splitlines(), 1):
            if "quad" in line:
                continue
            for m in bare.finditer(line):
                if not re.search(r"(Eqs?\.|Tables?|Figs?\.)\s*$", line[: m.start()]):
                    hits.append(f"{Path(p).relative_to(ROOT)}:{i}: {m.group(0)}")
    assert hits == []
