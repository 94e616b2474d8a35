"""The layering rules (issue 13 item 6) run in the test suite: import-linter's contracts from
pyproject.toml ([tool.importlinter]) must all be kept."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_import_contracts_are_kept():
    exe = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    if not Path(exe).exists():
        pytest.fail("lint-imports is not installed: pip install -e '.[test]'")
    out = subprocess.run([exe], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert "0 broken" in out.stdout


def test_no_private_name_is_imported_across_modules():
    """Issue 13 item 3: a name with a leading underscore stays in its module (tests aside)."""
    import ast

    hits = []
    for pkg in ("analysis", "dem", "silo_io", "silo", "benchmarks"):
        for p in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(p.read_text())):
                if isinstance(node, ast.ImportFrom) and node.module != "__future__":
                    hits += [
                        f"{p.relative_to(ROOT)}:{node.lineno} {a.name}"
                        for a in node.names
                        if a.name.startswith("_")
                    ]
    assert hits == []


def test_the_api_reference_lists_every_module():
    """docs/api/index.rst (make docs) has an automodule for every module of analysis/ and
    silo_io/, so a new module is not left out of the reference."""
    import pkgutil
    from pathlib import Path

    import analysis
    import silo_io

    index = (Path(__file__).parents[2] / "docs" / "api" / "index.rst").read_text()
    listed = {ln.split("::")[1].strip() for ln in index.splitlines() if "automodule::" in ln}
    modules = {
        m.name
        for pkg in (analysis, silo_io)
        for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + ".")
        if not m.ispkg
    }
    assert modules - listed == set(), f"add to docs/api/index.rst: {sorted(modules - listed)}"
