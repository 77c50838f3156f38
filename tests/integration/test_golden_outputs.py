"""Golden test: the JSON outputs of deterministic CLI runs are unchanged, field by field.

The stored documents are in ``tests/golden/`` (one per case of ``tests/golden/cases.py``).
Floats must agree to a relative 1e-9 (absolute 1e-12 near zero), strings, integers, booleans,
``null`` and the set of keys exactly, list lengths exactly. Only the keys in
``cases.VOLATILE_KEYS`` (timestamps, versions, wall-clock timings) are compared by presence,
and the scratch folder in paths by a placeholder. A deliberate output change is recorded by
``PYTHONPATH=src python tests/golden/regenerate.py`` (see its docstring).
"""

from __future__ import annotations

import json
import math

import pytest

from tests._helpers import REPO_ROOT
from tests.golden.cases import CASES, STD_RTOL, VOLATILE_KEYS, run_case

GOLDEN = REPO_ROOT / "tests" / "golden"

RTOL = 1e-9
ATOL = 1e-12
REGENERATE = "PYTHONPATH=src python tests/golden/regenerate.py"


def differences(
    expected: object, actual: object, where: str = "", rtol: float = RTOL, atol: float = ATOL
) -> list[str]:
    """Every place where ``actual`` departs from ``expected``, as ``path: what`` lines.

    Floats agree within ``rtol`` (relative, dimensionless; :data:`STD_RTOL` under a key
    holding ``std``) or ``atol`` (absolute); rigid-body frequencies (numerically zero, Hz)
    within 1e-2 Hz.
    """
    if isinstance(expected, dict) and isinstance(actual, dict):
        found = []
        missing, extra = expected.keys() - actual.keys(), actual.keys() - expected.keys()
        if missing or extra:
            found.append(f"{where or '/'}: keys missing {sorted(missing)}, new {sorted(extra)}")
        for key in expected.keys() & actual.keys():
            if key not in VOLATILE_KEYS:
                tol = max(rtol, STD_RTOL) if "std" in key else rtol
                found += differences(expected[key], actual[key], f"{where}/{key}", tol, atol)
        return found
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{where}: length {len(actual)}, expected {len(expected)}"]
        found = []
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            found += differences(e, a, f"{where}[{i}]", rtol, atol)
        return found
    if type(expected) is float and type(actual) is float:
        floor = 1e-2 if "rigid_body" in where else atol
        if math.isclose(expected, actual, rel_tol=rtol, abs_tol=floor) or (
            math.isnan(expected) and math.isnan(actual)
        ):
            return []
        return [f"{where}: {actual!r}, expected {expected!r}"]
    if type(expected) is not type(actual) or expected != actual:
        return [f"{where}: {actual!r}, expected {expected!r}"]
    return []


def test_comparison_sees_a_change_in_the_tenth_digit():
    base = {"a": [1.0, {"b": "x", "n": 3}], "created_utc": "then"}
    assert differences(base, {"a": [1.0, {"b": "x", "n": 3}], "created_utc": "now"}) == []
    assert differences(base, {"a": [1.0 + 1e-8, {"b": "x", "n": 3}], "created_utc": "t"})
    assert differences(base, {"a": [1.0, {"b": "y", "n": 3}], "created_utc": "t"})
    assert differences(base, {"a": [1.0, {"b": "x", "n": 3.0}], "created_utc": "t"})
    assert differences(base, {"a": [1.0, {"b": "x"}], "created_utc": "t"})


@pytest.mark.parametrize(
    "case",
    [pytest.param(c, marks=[pytest.mark.slow] if c.slow else [], id=c.name) for c in CASES],
)
def test_cli_output_matches_golden(case, tmp_path):
    stored = GOLDEN / f"{case.name}.json"
    assert stored.is_file(), f"{stored} missing: run {REGENERATE} {case.name}"
    expected = json.loads(stored.read_text())
    actual = json.loads(json.dumps(run_case(case, tmp_path)))  # tuples etc. as JSON has them
    found = differences(expected, actual, rtol=case.rtol, atol=case.atol)
    assert not found, (
        f"{len(found)} difference(s) from {stored.name} (if intended: {REGENERATE} "
        f"{case.name}):\n" + "\n".join(found[:40])
    )
