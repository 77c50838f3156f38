"""Optional dependencies missing: one line naming the pip extra, never a traceback.

A package is made unimportable by setting its ``sys.modules`` entry to ``None`` (Python then
raises ``ImportError`` on import), which is what an environment without the extra does.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from railmodal._optional import MissingDependencyError
from tests._helpers import run_cli


def test_batch_status_without_sqlalchemy_names_the_batch_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "sqlalchemy", None)
    code, _out, err = run_cli(["batch", "status", "--store", tmp_path / "fleet.db"])
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "sqlalchemy" in err and "pip install 'railmodal[batch]'" in err


def test_shape_files_without_pyarrow_name_the_batch_extra(monkeypatch, tmp_path):
    from railmodal.batch.shapes import write_shapes

    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'railmodal\[batch\]'"):
        write_shapes(tmp_path / "shapes.parquet", [(0, np.ones((2, 1)), ["a", "b"])])
    assert not (tmp_path / "shapes.parquet").exists()


def test_dask_scheduler_without_distributed_names_the_batch_extra(monkeypatch):
    from railmodal.batch.runner import _DaskEngine

    monkeypatch.setitem(sys.modules, "distributed", None)
    expected = r"distributed: pip install 'railmodal\[batch\]'"
    with pytest.raises(MissingDependencyError, match=expected):
        _DaskEngine("local", 1)
