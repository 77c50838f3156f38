"""Every test under ``tests/integration/`` is marked ``slow``.

They run the CLI, subprocesses, services, the browser or whole workflows, so they are left
out of the fast subset ``python -m pytest -m "not slow"`` and run by ``python -m pytest``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Add the ``slow`` marker to the items collected from this folder (before ``-m``)."""
    for item in items:
        if HERE in Path(item.path).resolve().parents:
            item.add_marker(pytest.mark.slow)
