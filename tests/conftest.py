"""Shared test configuration: hypothesis profiles, shared fixtures and the ``slow`` marker.

Hypothesis runs derandomized (a fixed seed per test) so that CI is deterministic; the examples
it finds are kept in ``.hypothesis/``. To hunt for new failing cases, run
``python -m pytest --hypothesis-profile=explore --hypothesis-seed=random``.

Layout (see CONTRIBUTING.md, "Tests layout"): ``tests/unit/`` holds fast, isolated tests of
one algorithm or module; ``tests/integration/`` the CLI, the demo, the built-in FE frame,
batch runs with services, the browser and end-to-end checks. Every test under
``tests/integration/`` is marked ``slow`` by ``tests/integration/conftest.py``; a slow test
under ``tests/unit/`` carries ``@pytest.mark.slow`` itself, or, in the modules listed in
:data:`SLOW_TESTS`, is marked from here. ``python -m pytest -m "not slow"`` is the fast subset
(under a minute); ``python -m pytest`` runs everything.
"""

from __future__ import annotations

import fnmatch
import warnings
from pathlib import Path

import pytest
from hypothesis import settings

from tests._helpers import DATA_DIR, REPO_ROOT, TESTS_DIR, shared_dir_candidates

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile("ci")

SLOW_TESTS: dict[str, tuple[str, ...]] = {}
"""Slow tests of ``tests/unit/`` modules that other work streams were editing when the layout
was introduced, so the marker could not be written into them: module path (relative to
``tests/``) → test function names (``"*"``: every test of the module). Measured with
``--durations=0`` (see CONTRIBUTING.md). Prefer ``@pytest.mark.slow`` in the module itself;
an entry here can move there whenever the module is next edited."""

UNMARKED_SLOW_S = 1.0
"""A test not marked ``slow`` whose call takes longer than this (s) is named at the end of
the run, so that the fast subset stays fast as tests are added."""


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository clone (or worktree) these tests belong to."""
    return REPO_ROOT


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """``tests/data/``: the small test files kept in the repository."""
    return DATA_DIR


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The shared test data folder (``../shared`` beside the clone), skipping when absent.

    Looked up in this order: ``RAILMODAL_SHARED_DIR`` (or the older ``RAILMODAL_SHARED``)
    when set, else ``shared/`` beside the clone, else, in a git worktree, ``shared/`` beside
    its main clone. The data are never copied into the repository.
    """
    candidates = shared_dir_candidates()
    for path in candidates:
        if path.is_dir():
            return path
    pytest.skip(
        "shared test data not found (looked in "
        + ", ".join(str(p) for p in candidates)
        + "; set RAILMODAL_SHARED_DIR)"
    )


def _slow_entry(item: pytest.Item) -> tuple[str, str] | None:
    """The :data:`SLOW_TESTS` key matching ``item``'s module and the item's function name."""
    try:
        module = item.path.relative_to(TESTS_DIR).as_posix()
    except ValueError:
        return None
    name = getattr(item, "originalname", item.name)
    for pattern in SLOW_TESTS:
        if fnmatch.fnmatch(module, pattern):
            return pattern, name
    return None


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the tests listed in :data:`SLOW_TESTS` ``slow`` (before ``-m`` selects)."""
    seen: dict[str, set[str]] = {}
    for item in items:
        entry = _slow_entry(item)
        if entry is None:
            continue
        pattern, name = entry
        seen.setdefault(pattern, set()).add(name)
        names = SLOW_TESTS[pattern]
        if "*" in names or name in names:
            item.add_marker(pytest.mark.slow)
    for pattern, collected in seen.items():
        missing = set(SLOW_TESTS[pattern]) - collected - {"*"}
        if missing:
            warnings.warn(
                f"tests/conftest.py SLOW_TESTS names tests not in {pattern}: "
                + ", ".join(sorted(missing)),
                pytest.PytestWarning,
                stacklevel=1,
            )


_unmarked_slow: list[tuple[float, str]] = []


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    """Remember the calls of unmarked tests that took longer than :data:`UNMARKED_SLOW_S`."""
    if report.when == "call" and report.duration > UNMARKED_SLOW_S:
        if "slow" not in report.keywords:
            _unmarked_slow.append((report.duration, report.nodeid))


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    """Name the unmarked tests slower than :data:`UNMARKED_SLOW_S` (candidates for ``slow``)."""
    if not _unmarked_slow:
        return
    terminalreporter.section(f"tests not marked slow that took > {UNMARKED_SLOW_S:.1f} s")
    for seconds, nodeid in sorted(_unmarked_slow, reverse=True):
        terminalreporter.write_line(f"{seconds:7.2f} s  {nodeid}")
