"""The house rules a reader relies on to find things: every test in a layer, helpers apart."""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]


def test_every_test_file_is_in_a_layer() -> None:
    # tests/test_reference.py is the refactors' guard and stays where the issues name it.
    loose = sorted(p.name for p in TESTS.glob("test_*.py") if p.name != "test_reference.py")
    assert not loose, f"move {loose} into a layer's folder under tests/"


def test_no_test_module_imports_from_another_test_module() -> None:
    borrowed = []
    for path in TESTS.rglob("test_*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                last = node.module.rsplit(".", 1)[-1]
                if last.startswith("test_") and (node.level or node.module.startswith("tests.")):
                    borrowed.append(f"{path.relative_to(TESTS)}: from {node.module}")
    assert not borrowed, f"put shared helpers in a helper module: {borrowed}"
