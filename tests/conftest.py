"""Shared test configuration.

Hypothesis runs derandomized (a fixed seed per test) so that CI is deterministic; the examples
it finds are kept in ``.hypothesis/``. To hunt for new failing cases, run
``python -m pytest --hypothesis-profile=explore --hypothesis-seed=random``.
"""

from __future__ import annotations

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile("ci")
