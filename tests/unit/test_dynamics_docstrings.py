"""The Examples sections of the dynamics docstrings run and print what they claim."""

from __future__ import annotations

import doctest
import importlib

import pytest


@pytest.mark.parametrize(
    "name",
    ["railmodal.dynamics.wilson_theta", "railmodal.dynamics.newmark",
     "railmodal.dynamics.exact"],
)
def test_docstring_examples(name):
    module = importlib.import_module(name)  # the module, not the function of that name
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0
    assert result.failed == 0
