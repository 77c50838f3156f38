"""Atomic writes leave nothing half-written; the code base is ruff clean; no import-time
side effects."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from railmodal.io.atomic import atomic_write, atomic_write_text
from tests._helpers import REPO_ROOT


def test_atomic_write_keeps_old_content_on_failure(tmp_path):
    target = tmp_path / "result.json"
    atomic_write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_write(target) as handle:
        handle.write("partial")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_ruff_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.skip("ruff is not installed")
    targets = [p for p in ("src", "tests", "benchmarks") if (REPO_ROOT / p).exists()]
    result = subprocess.run(
        [ruff, "check", *targets], cwd=REPO_ROOT, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_importing_railmodal_has_no_side_effects():
    code = (
        "import sys, warnings, numpy, scipy.linalg, scipy.signal, pydantic, yaml; "
        "before = list(warnings.filters); import railmodal, railmodal.cli, "
        "railmodal.vehicle, railmodal.modal; "
        "assert warnings.filters == before, 'warning filters changed'; "
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported'; "
        "import logging; assert not logging.getLogger().handlers, 'log handler installed'"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr


def test_atomic_write_gives_normal_permissions(tmp_path):
    import os

    target = tmp_path / "out.txt"
    atomic_write_text(target, "x")
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask
