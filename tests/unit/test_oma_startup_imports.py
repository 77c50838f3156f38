"""The PolyMAX path of ``railmodal oma`` imports no scipy (issue #17: start-up time).

Importing any scipy subpackage costs about 0.2 s (``scipy._lib._array_api``); the PolyMAX
identification, from reading the record to writing the JSON, runs on numpy alone. Checked in
a fresh interpreter, so that modules loaded by other tests do not hide an import.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap


def _scipy_modules_after(code: str) -> list[str]:
    script = textwrap.dedent(code) + (
        "\nimport sys\nprint(' '.join(m for m in sys.modules if m.split('.')[0] == 'scipy'))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=120
    )
    return done.stdout.split()


def test_importing_the_oma_command_loads_no_scipy():
    loaded = _scipy_modules_after(
        "import railmodal.cli.oma, railmodal.oma.analysis, railmodal.io.readers, "
        "railmodal.io.results"
    )
    assert loaded == []


def test_a_polymax_identification_loads_no_scipy():
    loaded = _scipy_modules_after(
        """
        import numpy as np
        from railmodal.oma.analysis import OmaSettings, operational_modal_analysis

        rng = np.random.default_rng(0)
        rate_hz, n = 128.0, 128 * 60
        t = np.arange(n) / rate_hz
        modal = np.zeros((2, n))
        for k, (f_hz, zeta) in enumerate([(9.0, 0.02), (21.0, 0.015)]):
            w = 2 * np.pi * f_hz
            r = np.exp(-zeta * w / rate_hz)
            a1, a2 = 2 * r * np.cos(w * np.sqrt(1 - zeta**2) / rate_hz), -r * r
            force = rng.standard_normal(n)
            for i in range(2, n):
                modal[k, i] = a1 * modal[k, i - 1] + a2 * modal[k, i - 2] + force[i]
        data = rng.standard_normal((4, 2)) @ modal + 0.01 * rng.standard_normal((4, n))
        result = operational_modal_analysis(
            data, sample_rate_hz=rate_hz, settings=OmaSettings(method="polymax")
        )
        assert len(result.modes.modes) >= 1
        """
    )
    assert loaded == []
