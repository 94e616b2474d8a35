"""The equation index (issue 13 item 7): which function implements each thesis equation and
table it cites, and which tests exercise it.

Docstrings cite the thesis in one notation: ``Eq. (3.8)`` / ``Eqs. (3.8)-(3.11)`` for
equations, ``§3.8`` for sections, ``Table 3.8`` for tables. :func:`index` reads every module,
class and function docstring under ``analysis/`` for those citations (an equation range
stands for each equation in it) and every test module for the functions it imports or names;
``python -m analysis.equations`` writes ``docs/equations.md``, and a test keeps that file equal
to what the code cites.
"""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EQ = re.compile(r"Eqs?\. \((\d+)\.(\d+)\)(?:\s*-\s*\((\d+)\.(\d+)\))?")
TABLE = re.compile(r"Tables? (\d+)\.(\d+)(?:\s*-\s*(\d+)\.(\d+))?")


def _expand(m: re.Match) -> list[str]:
    ch, a = int(m.group(1)), int(m.group(2))
    b = int(m.group(4)) if m.group(3) and int(m.group(3)) == ch else a
    return [f"{ch}.{k}" for k in range(a, max(a, b) + 1)]


def cited(text: str) -> tuple[set[str], set[str]]:
    """The equations and tables a docstring cites (``Eq. (3.8)``, ``Eqs. (7.16)-(7.17)``,
    ``Table 3.6``), ranges expanded.

    Parameters
    ----------
    text : the docstring

    Returns
    -------
    equations, tables : set of str
        their numbers (``"3.8"``)
    """
    eqs = {e for m in EQ.finditer(text) for e in _expand(m)}
    tabs = {t for m in TABLE.finditer(text) for t in _expand(m)}
    return eqs, tabs


def _objects(path: Path, module: str):
    """(qualified name, docstring) of the module and its top-level functions and classes."""
    tree = ast.parse(path.read_text())
    yield module, ast.get_docstring(tree) or ""
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            yield f"{module}.{node.name}", ast.get_docstring(node) or ""
            if isinstance(node, ast.ClassDef):
                for sub in node.body:
                    if isinstance(sub, ast.FunctionDef):
                        yield f"{module}.{node.name}.{sub.name}", ast.get_docstring(sub) or ""


@dataclass(frozen=True)
class EquationIndex:
    """Which code cites which thesis equation and table, and which tests exercise it.

    Attributes
    ----------
    equations : equation number (``"3.8"``) -> the dotted names whose docstrings cite it
    tables : table number (``"3.6"``) -> the dotted names whose docstrings cite it
    tests : dotted name -> the test files (relative to the repository) that exercise it
    """

    equations: dict
    tables: dict
    tests: dict


def index(root: Path = ROOT) -> EquationIndex:
    """Which code under ``analysis/`` cites which thesis equation and table, and which tests under
    ``tests/`` exercise it.

    Parameters
    ----------
    root : the repository

    Returns
    -------
    EquationIndex
    """
    eqs, tabs = defaultdict(set), defaultdict(set)
    names = []
    for p in sorted((root / "analysis").rglob("*.py")):
        module = ".".join(p.relative_to(root).with_suffix("").parts).removesuffix(".__init__")
        if module == "analysis.equations":
            continue
        for name, doc in _objects(p, module):
            e, t = cited(doc)
            for x in e:
                eqs[x].add(name)
            for x in t:
                tabs[x].add(name)
            if e or t:
                names.append((name, module))
    tests = defaultdict(set)
    test_text = {p: p.read_text() for p in sorted((root / "tests").rglob("test_*.py"))}
    for name, module in names:
        # a test exercises a name when it imports its module (dotted, or "from parent import
        # module") and, for a function or class, names it
        parent, _, leaf = module.rpartition(".")
        attr = name[len(module) + 1 :].split(".")[0]
        for p, text in test_text.items():
            imported = re.search(rf"\b{re.escape(module)}\b", text) or re.search(
                rf"from {re.escape(parent)} import [^\n]*\b{leaf}\b", text
            )
            if imported and (not attr or re.search(rf"\b{re.escape(attr)}\b", text)):
                tests[name].add(str(p.relative_to(root)))
    key = lambda s: tuple(int(v) for v in s.split("."))  # noqa: E731
    return EquationIndex(
        equations={k: sorted(v) for k, v in sorted(eqs.items(), key=lambda kv: key(kv[0]))},
        tables={k: sorted(v) for k, v in sorted(tabs.items(), key=lambda kv: key(kv[0]))},
        tests={k: sorted(v) for k, v in tests.items()},
    )


def markdown(ix: EquationIndex) -> str:
    """``docs/equations.md`` from :func:`index`.

    Parameters
    ----------
    ix : the index

    Returns
    -------
    str
    """
    lines = [
        "# Equation and table index",
        "",
        "Every thesis equation and table a docstring under `analysis/` cites, the functions that",
        "cite it and the test files that exercise them. Written by `python -m analysis.equations`;",
        "`tests/unit/test_equation_index.py` fails when this file and the code disagree.",
        "",
    ]
    for kind, title in (("equations", "Equation"), ("tables", "Table")):
        lines += [
            f"## {title}s",
            "",
            f"| {title.lower()} | implemented or cited in | tests |",
            "|---|---|---|",
        ]
        for k, funcs in getattr(ix, kind).items():
            tests = sorted({t for f in funcs for t in ix.tests.get(f, [])})
            cell = "<br>".join(f"`{f}`" for f in funcs)
            lines.append(
                f"| {'Eq. (' + k + ')' if kind == 'equations' else 'Table ' + k} | {cell} | "
                + ("<br>".join(f"`{t}`" for t in tests) or "-")
                + " |"
            )
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    out = ROOT / "docs" / "equations.md"
    out.write_text(markdown(index()))
    print(f"wrote {out}")
