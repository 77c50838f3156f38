"""mypy over ``src/railmodal`` with the configuration in ``pyproject.toml`` ([tool.mypy]).

Every module must be clean, except those listed with their error count in
``[tool.railmodal.mypy-pending]``; a listed module must have exactly that count (so the list
only shrinks). Skipped only where mypy is not installed.
"""

from __future__ import annotations

import re
import subprocess
import sys
from collections import Counter

import pytest

from tests._pending import ROOT, compare, pending

ERROR = re.compile(r"^(?P<path>src/railmodal/[^:]+\.py):\d+(?::\d+)?: error: ")


def module_name(path: str) -> str:
    """Return the dotted module name of ``src/railmodal/...py``."""
    name = path.removeprefix("src/").removesuffix(".py").replace("/", ".")
    return name.removesuffix(".__init__")


@pytest.mark.slow  # 30-60 s without a mypy cache; CI runs the slow tests too
def test_mypy_clean_outside_the_pending_list():
    pytest.importorskip("mypy", reason="mypy is not installed (it is in the 'test' extra)")
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "mypy",
            "--config-file",
            "pyproject.toml",
            "--no-error-summary",
            "--no-pretty",
            "--show-error-codes",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    errors = [line for line in run.stdout.splitlines() if ERROR.match(line)]
    # Exit 1 is "type errors found"; anything else (2: crash or bad configuration) is fatal.
    assert run.returncode in (0, 1), run.stdout + run.stderr
    assert run.returncode == 0 or errors, run.stdout + run.stderr
    measured = Counter(module_name(ERROR.match(line)["path"]) for line in errors)
    problems = compare(measured, pending("mypy-pending"), "tool.railmodal.mypy-pending")
    listed = set(pending("mypy-pending"))
    details = [line for line in errors if module_name(ERROR.match(line)["path"]) not in listed]
    assert not problems, "\n".join([*problems, "", *details])
