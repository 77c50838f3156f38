"""Every public function and method of the recordings modules documents each argument."""

from __future__ import annotations

import importlib
import inspect

import pytest

MODULES = [
    "railmodal.units",
    "railmodal.checks",
    "railmodal.recording",
    "railmodal.signal.preprocess",
    "railmodal.io.readers",
    "railmodal.io.readers.npz",
    "railmodal.io.readers.csv",
    "railmodal.io.readers.hdf5",
    "railmodal.io.readers.mat",
    "railmodal.io.readers.uff",
    "railmodal.io.readers.uff_modal",
    "railmodal.io.readers.tdms",
    "railmodal.io.readers.mdf",
    "railmodal.io.readers.wav",
    "railmodal.io.writers",
    "railmodal.io.writers.npz",
    "railmodal.io.writers.hdf5",
    "railmodal.io.writers.csv",
    "railmodal.io.writers.uff",
    "railmodal.io.writers.channel_table",
]


def public_functions(module_name):
    module = importlib.import_module(module_name)
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
            continue
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if inspect.isfunction(member) and not attr.startswith("_"):
                    yield f"{name}.{attr}", member


@pytest.mark.parametrize("module_name", MODULES)
def test_arguments_are_documented(module_name):
    pytest.importorskip("h5py")
    undocumented = []
    for name, function in public_functions(module_name):
        doc = inspect.getdoc(function) or ""
        params = [p for p in inspect.signature(function).parameters if p not in ("self", "cls")]
        missing = [p for p in params if p.lstrip("*") not in doc]
        if not doc or missing:
            undocumented.append(f"{name}: {missing if doc else 'no docstring'}")
    assert not undocumented, undocumented
