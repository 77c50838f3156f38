"""The CLI runs whose JSON outputs are kept as golden files (see ``regenerate.py``).

Each case writes its inputs into a scratch folder and returns the command-line arguments of
one deterministic ``railmodal`` run plus the output it writes: a JSON file (``--json FILE``)
or, for ``--json`` flags that print, the standard output. The recordings are generated here
with numpy alone (a fixed seed), so that a change inside railmodal's own synthetic-data
modules does not change the inputs of the golden runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Keys whose values differ between runs or machines: compared by presence only, at any depth.
VOLATILE_KEYS = frozenset(
    {"created_utc", "railmodal_version", "elapsed_s", "time", "cpu_s", "timings_s", "factorization"}
)

#: Stands for the scratch folder of a run in the stored documents (paths are compared after it).
FOLDER_TOKEN = "<folder>"


@dataclass(frozen=True)
class Case:
    """One golden CLI run.

    Attributes
    ----------
    name : str
        File stem of the golden JSON in ``tests/golden/``.
    arguments : callable
        ``arguments(folder)`` writes the inputs into ``folder`` and returns the ``railmodal``
        arguments; the token ``{out}`` stands for the JSON output file.
    stdout : bool
        The command prints its JSON on standard output instead of writing ``{out}``.
    slow : bool
        Takes minutes (run with ``-m slow``).
    volatile : frozenset of str
        Further keys of this case that vary between runs.
    rtol : float
        Relative tolerance of the floats (dimensionless). 1e-9 for the well-conditioned
        outputs; 1e-4 for identification from noisy records, whose results move by up to
        ~2e-4 (damping) when the input changes in its last bit (measured on the OMA case:
        another BLAS on another machine gives such changes).
    atol : float
        Absolute tolerance of the floats (in the unit of each field).
    """

    name: str
    arguments: Callable[[Path], list[str]]
    stdout: bool = False
    slow: bool = False
    volatile: frozenset[str] = field(default_factory=frozenset)
    rtol: float = 1e-9
    atol: float = 1e-12


#: Relative tolerance of spreads and standard deviations (keys holding ``std``): statistics
#: over a few orders or sub-records, ~1e-2 sensitive to a last-bit change of the input.
STD_RTOL = 5e-2


def ambient_record(path: Path, *, rate_hz: float = 256.0, duration_s: float = 40.0) -> Path:
    """Write an NPZ ambient record: three modes driven by seeded white noise.

    Each modal coordinate is the sampled impulse response of a viscously damped oscillator
    (recursion ``q[n] = 2 r cos(ω_d T) q[n-1] − r² q[n-2] + w[n]``, ``r = exp(−ζ ω_n T)``)
    driven by independent Gaussian noise; six channels mix them with fixed shapes and carry
    1 % measurement noise. Frequencies 11.0, 23.5, 41.0 Hz; damping ratios 0.015, 0.02, 0.01.
    """
    rng = np.random.default_rng(20261221)
    frequencies_hz = np.array([11.0, 23.5, 41.0])
    damping = np.array([0.015, 0.02, 0.01])
    period_s = 1.0 / rate_hz
    n = round(rate_hz * duration_s)
    omega = 2.0 * math.pi * frequencies_hz
    r = np.exp(-damping * omega * period_s)
    a1 = 2.0 * r * np.cos(omega * np.sqrt(1.0 - damping**2) * period_s)
    a2 = -(r**2)
    forcing = rng.standard_normal((n, 3))
    modal = np.zeros((n, 3))
    for k in range(2, n):
        modal[k] = a1 * modal[k - 1] + a2 * modal[k - 2] + forcing[k]
    shapes = rng.standard_normal((6, 3))
    data = shapes @ modal.T
    data += 0.01 * data.std() * rng.standard_normal(data.shape)
    np.savez(path, data=data, fs=rate_hz, channels=np.array([f"acc{i}" for i in range(6)]))
    return path


def decay_record(path: Path) -> Path:
    """Write an NPZ free decay: 1.0 Hz (ζ 0.2) and 9.0 Hz (ζ 0.05) on four channels, 500 Hz."""
    rng = np.random.default_rng(0)
    rate_hz, duration_s = 500.0, 8.0
    t = np.arange(round(rate_hz * duration_s)) / rate_hz
    data = np.zeros((4, t.size))
    for damped_hz, zeta in ((1.0, 0.2), (9.0, 0.05)):
        omega_d = 2 * math.pi * damped_hz
        sigma = zeta * omega_d / math.sqrt(1 - zeta**2)
        data += np.outer(rng.standard_normal(4), np.exp(-sigma * t) * np.cos(omega_d * t + 0.3))
    data += 1e-3 * rng.standard_normal(data.shape)
    np.savez(path, data=data, fs=rate_hz, channels=np.array(["a1", "a2", "a3", "a4"]))
    return path


def _plan_template(folder: Path) -> Path:
    from click.testing import CliRunner

    from railmodal.cli import cli

    result = CliRunner().invoke(cli, ["plan", "template"], catch_exceptions=False)
    path = folder / "plan.yaml"
    path.write_text(result.output)
    return path


CASES: tuple[Case, ...] = (
    Case("vehicle_modes", lambda d: ["vehicle", "modes", "--json", "{out}"]),
    Case(
        "vehicle_droptest_a",
        lambda d: ["vehicle", "droptest", "--condition", "a", "--duration", "3", "--json", "{out}"],
    ),
    Case(
        "oma_polymax",
        lambda d: ["oma", str(ambient_record(d / "amb.npz")), "--json", "{out}"],
        rtol=1e-4,
    ),
    Case(
        "oma_ssi",
        lambda d: [
            "oma",
            str(ambient_record(d / "amb.npz")),
            "--method",
            "ssi",
            "--fmin",
            "5",
            "--fmax",
            "60",
            "--json",
            "{out}",
        ],
        rtol=1e-4,
    ),
    Case(
        "oma_fdd",
        lambda d: [
            "oma",
            str(ambient_record(d / "amb.npz")),
            "--method",
            "fdd",
            "--freqs",
            "11,23.5,41",
            "--json",
            "{out}",
        ],
        rtol=1e-4,
    ),
    Case(
        "identify_decay",
        lambda d: [
            "identify",
            "decay",
            str(decay_record(d / "drop.npz")),
            "--fmax",
            "15",
            "--json",
            "{out}",
        ],
    ),
    Case(
        "data_info_npz",
        lambda d: ["data", "info", str(ambient_record(d / "amb.npz")), "--json"],
        stdout=True,
    ),
    Case(
        "plan_template",
        lambda d: ["plan", str(_plan_template(d)), "--speed", "80:120:20", "--json", "{out}"],
    ),
    Case(
        "plan_quick",
        lambda d: [
            "plan",
            "--mode",
            "12.3",
            "--mode",
            "40",
            "--mode",
            "71.5",
            "--speed",
            "80:120:20",
            "--orders",
            "1-8",
            "--json",
            "{out}",
        ],
    ),
    Case(
        "demo_quick",
        lambda d: ["demo", "--quick", "--no-report", "--out", str(d / "demo")],
        slow=True,
        # the FE results differ between two runs in different processes by up to ~1e-3
        # relative in small effective masses (kg) and ~1e-4 in sensor shapes (measured
        # 2026-12-21; frequencies ~1e-8): the iterative eigen solution's tolerance
        rtol=5e-3,
        atol=1e-4,
    ),
)


def run_case(case: Case, folder: Path) -> object:
    """Run ``case`` in ``folder`` and return its JSON document (a dict or list)."""
    import json

    from click.testing import CliRunner

    from railmodal.cli import cli

    out = folder / f"{case.name}.json"
    args = [a.replace("{out}", str(out)) for a in case.arguments(folder)]
    result = CliRunner().invoke(cli, ["-q", *args], catch_exceptions=False)
    if result.exit_code != 0:
        raise RuntimeError(f"{case.name}: exit code {result.exit_code}: {result.output}")
    if case.stdout:
        document = json.loads(result.stdout)
    elif case.name.startswith("demo"):
        document = demo_documents(folder / "demo")
    else:
        document = json.loads(out.read_text())
    return _relative_paths(document, str(folder))


def _relative_paths(value: object, folder: str) -> object:
    """``value`` with the scratch ``folder`` in every string replaced by ``FOLDER_TOKEN``."""
    if isinstance(value, dict):
        return {k: _relative_paths(v, folder) for k, v in value.items()}
    if isinstance(value, list):
        return [_relative_paths(v, folder) for v in value]
    if isinstance(value, str):
        return value.replace(folder, FOLDER_TOKEN)
    return value


#: The demo's documents are all compared field by field (the demo is reproducible run to
#: run since the FE mesh and eigen solution are: see :func:`railmodal.fem.mesh.frame_mesh`).
#: A list longer than :data:`LONG_LIST` (the plan's 24 000 checks) is stored as a digest.
LONG_LIST = 32
#: Demo outputs compared by their keys only: the OMA of the synthetic records and what is
#: built on it (correlation, plan, summary) make discrete choices (reference channels,
#: poles kept) that a last-bit change of the FE modes can flip on another machine's BLAS;
#: the vehicle, drop-test and FE results are compared number by number.
DEMO_STRUCTURE_ONLY = ("oma/", "correlation/", "plan/", "summary.json")


def _flatten(value: object, prefix: str, out: dict[str, object]) -> None:
    if isinstance(value, dict):
        for key, item in value.items():
            _flatten(item, f"{prefix}/{key}", out)
    elif isinstance(value, list):
        for item in value:
            _flatten(item, f"{prefix}[]", out)
    else:
        out.setdefault(prefix, []).append(value)  # type: ignore[union-attr]


def digest(value: object) -> object:
    """``value`` with every list longer than :data:`LONG_LIST` replaced by a digest.

    The digest keeps the length, the first 8 items and, over all items, the sum of every
    numeric leaf and the count of every other leaf value by its path in the item, so that a
    change of any number or verdict in the list shows (the sums are compared to the same
    relative tolerance as single numbers).
    """
    if isinstance(value, dict):
        return {k: digest(_unsigned(v) if k == "shape" else v) for k, v in value.items()}
    if isinstance(value, list):
        if len(value) <= LONG_LIST:
            return [digest(v) for v in value]
        leaves: dict[str, object] = {}
        for item in value:
            _flatten(item, "", leaves)
        sums: dict[str, float] = {}
        counts: dict[str, dict[str, int]] = {}
        for path, values in sorted(leaves.items()):
            numbers = [v for v in values if isinstance(v, int | float) and not isinstance(v, bool)]
            if numbers:
                sums[path or "."] = float(sum(numbers))
            others = [
                json_key(v) for v in values if not isinstance(v, int | float) or isinstance(v, bool)
            ]
            if others:
                tally: dict[str, int] = {}
                for key in others:
                    tally[key] = tally.get(key, 0) + 1
                counts[path or "."] = dict(sorted(tally.items()))
        return {
            "n": len(value),
            "first": [digest(v) for v in value[:8]],
            "sums": sums,
            "counts": counts,
        }
    return value


def _unsigned(value: object) -> object:
    """A mode shape with every number replaced by its magnitude.

    A mode shape's sign is arbitrary; the FE solver fixes it by its largest component, which
    two nearly equal components of opposite sign can swap between runs."""
    if isinstance(value, dict):
        return {k: _unsigned(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_unsigned(v) for v in value]
    if isinstance(value, float | int) and not isinstance(value, bool):
        return abs(value)
    return value


def json_key(value: object) -> str:
    """A leaf value as a string key (``None``, booleans and strings)."""
    return value if isinstance(value, str) else repr(value)


def demo_documents(folder: Path) -> dict[str, object]:
    """The demo's JSON files: their names and their content (long lists digested), by name."""
    import json

    names = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*.json"))
    documents: dict[str, object] = {"files": names}
    for name in names:
        document = json.loads((folder / name).read_text())
        if name.startswith(DEMO_STRUCTURE_ONLY):
            # the key structure only: see DEMO_STRUCTURE_ONLY
            documents[name] = (
                sorted(document) if isinstance(document, dict) else type(document).__name__
            )
        else:
            documents[name] = digest(document)
    return documents
