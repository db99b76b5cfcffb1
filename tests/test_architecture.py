"""Dependency direction: processing never imports the virtual site; the library never imports the workflow."""

import ast
from pathlib import Path

import pytest

from tests.conftest import REPO

PKG = REPO / "roadtex"
# Packages allowed to use the virtual test site: the site itself (and its generator).
SITE_USERS = {"site"}
# Packages allowed to read a campaign's truth/: validation (and the site that writes it).
TRUTH_READERS = {"site", "validation"}


def _modules():
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG)
        yield path, rel.parts[0] if len(rel.parts) > 1 else ""


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module


@pytest.mark.parametrize("path, package", list(_modules()), ids=lambda v: str(v))
def test_dependency_direction(path, package):
    for name in _imports(path):
        if package not in SITE_USERS:
            assert not name.startswith("roadtex.site"), f"{path} imports the virtual test site ({name})"
        assert not name.startswith(("scripts", "snakemake")), f"{path} imports the workflow ({name})"


def _string_literals(path: Path):
    """String constants of a module, docstrings excluded."""
    tree = ast.parse(path.read_text())
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
            if node.body and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant):
                docs.add(id(node.body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            yield node.value


# The manifest reader names truth/ only to refuse measurement files inside it.
TRUTH_REFUSERS = {PKG / "campaign" / "manifest.py"}


def test_processing_code_never_names_truth_files():
    offenders = [str(path) for path, package in _modules()
                 if package not in TRUTH_READERS and path not in TRUTH_REFUSERS
                 and any("truth" in s for s in _string_literals(path))]
    assert not offenders, offenders


def test_scripts_are_thin():
    # One entry point per rule: unpack snakemake, call the library, write outputs.
    for path in sorted((REPO / "scripts").glob("*.py")):
        body = [n for n in ast.parse(path.read_text()).body if not isinstance(n, (ast.Import, ast.ImportFrom))]
        assert not any(isinstance(n, (ast.FunctionDef, ast.ClassDef)) for n in body), f"{path} defines logic"
        assert len(path.read_text().splitlines()) < 40, f"{path} is not thin"
