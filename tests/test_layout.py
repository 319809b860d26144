"""The package layout of ARCHITECTURE.md ("Python package"): the library never imports the
applications, the applications use only the public library, ``import smest`` stays light, and
every row of the command table names a module that implements a command."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import smest
from smest.apps.cli import COMMANDS

PACKAGE = Path(smest.__file__).resolve().parent


def _imports(path: Path) -> set[str]:
    """Absolute names of the modules ``path`` imports (relative imports resolved)."""
    package = list(path.relative_to(PACKAGE.parent).parts[:-1])  # the module's package
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.add(name)
            out.update(f"{name}.{a.name}" for a in node.names)
    return out


def _files(under: Path) -> list[Path]:
    return sorted(p for p in under.rglob("*.py"))


def test_library_never_imports_the_applications():
    apps = PACKAGE / "apps"
    # __main__.py is ``python -m smest``, the command line's entry: an application file.
    library = [p for p in _files(PACKAGE) if apps not in p.parents and p.name != "__main__.py"]
    assert len(library) > 10
    for path in library:
        bad = {m for m in _imports(path) if m == "smest.apps" or m.startswith("smest.apps.")}
        assert not bad, f"{path.relative_to(PACKAGE)} imports {sorted(bad)}"


def test_applications_use_only_the_public_library():
    files = _files(PACKAGE / "apps")
    assert len(files) > 10
    for path in files:
        bad = {m for m in _imports(path) if m.startswith(("smest._core", "smest._errors"))}
        assert not bad, f"{path.relative_to(PACKAGE)} imports {sorted(bad)}"


def test_import_smest_loads_no_plotting_and_no_application():
    code = (
        "import sys, smest, smest.ttc, smest.fusion, smest.baselines, smest.datasets; "
        "print(sorted(m for m in sys.modules if m.startswith(('matplotlib', 'smest.apps'))))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_command_table_rows_name_command_modules(name):
    module = importlib.import_module(COMMANDS[name].module)
    assert callable(module.add_arguments) and callable(module.run)
    assert COMMANDS[name].help


def test_command_table_is_what_the_parser_offers():
    from smest.apps.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert list(sub.choices) == list(COMMANDS)
