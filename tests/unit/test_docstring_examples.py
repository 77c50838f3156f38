"""The Examples sections of railmodal's docstrings run and print what they claim.

Every module under ``src/railmodal`` whose source holds a doctest prompt is run through
:mod:`doctest`; a module with a prompt that doctest does not find (for instance in a comment)
fails, so an Example cannot silently stop being collected (``+SKIP`` examples, which
need files, are collected and not run).
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

import railmodal

PACKAGE = Path(railmodal.__file__).parent


def modules_with_examples() -> list[str]:
    """Return the dotted names of the railmodal modules whose source holds ``>>>``."""
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if ">>> " in path.read_text(encoding="utf-8"):
            parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
            names.append(".".join(parts).removesuffix(".__init__"))
    return names


@pytest.mark.parametrize("name", modules_with_examples())
def test_docstring_examples(name):
    module = importlib.import_module(name)  # the module, not a function of the same name
    found = sum(len(test.examples) for test in doctest.DocTestFinder().find(module))
    assert found > 0, f"{name} has '>>> ' but doctest finds no example in it"
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
