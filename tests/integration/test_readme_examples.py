"""The ```python blocks of README.md run as written (each in a fresh namespace)."""

from __future__ import annotations

import re

import pytest

from tests._helpers import REPO_ROOT

README = REPO_ROOT / "README.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", README.read_text(encoding="utf-8"), re.M | re.S)


def test_readme_has_one_example_per_workflow():
    text = "\n".join(BLOCKS)
    for entry in (
        "vehicle_modes",
        "simulate_drop",
        "operational_modal_analysis",
        "solve_state",
        "FrequencyPlan",
    ):
        assert entry in text, entry


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # an example that writes a file writes it here
    code = compile(BLOCKS[index], f"README.md example {index + 1}", "exec")
    exec(code, {"__name__": "__readme__"})
