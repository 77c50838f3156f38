"""The Examples sections of the dynamics docstrings run and print what they claim."""

from __future__ import annotations

import doctest

import pytest

import railmodal.dynamics.exact
import railmodal.dynamics.newmark
import railmodal.dynamics.wilson_theta


@pytest.mark.parametrize(
    "module",
    [railmodal.dynamics.wilson_theta, railmodal.dynamics.newmark, railmodal.dynamics.exact],
)
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0
    assert result.failed == 0
