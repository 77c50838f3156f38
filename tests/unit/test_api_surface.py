"""The public surface: package exports, result-object methods, optional dependencies.

Each package ``__init__`` re-exports its workflow lazily: importing the package must not
import its heavy modules (checked in a fresh interpreter), and every exported name must
resolve to the object of the module that defines it.
"""

from __future__ import annotations

import importlib
import json
import subprocess
import sys

import numpy as np
import pytest

from railmodal._optional import MissingDependencyError, require
from railmodal.errors import InputError

PACKAGES = {
    "railmodal.oma": "operational_modal_analysis",
    "railmodal.fem": "solve_state",
    "railmodal.signal": "correlation_functions",
}


def _fresh_modules(code: str) -> set[str]:
    """Modules loaded by a fresh interpreter after running ``code``."""
    out = subprocess.run(
        [sys.executable, "-c", f"import sys\n{code}\nprint('\\n'.join(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return set(out.split())


@pytest.mark.parametrize("package, entry", PACKAGES.items())
def test_package_exports_its_workflow(package, entry):
    module = importlib.import_module(package)
    assert callable(getattr(module, entry))
    for name in module.__all__:
        value = getattr(module, name)
        assert getattr(value, "__name__", name) == name
    assert set(module.__all__) <= set(dir(module))
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        module.no_such_name  # noqa: B018


@pytest.mark.parametrize("package", PACKAGES)
def test_importing_a_package_imports_no_numerics(package):
    loaded = _fresh_modules(f"import {package}")
    heavy = {m for m in loaded if m.split(".")[0] in ("numpy", "scipy")}
    assert not heavy, sorted(heavy)[:5]


def test_oma_cli_path_does_not_import_scipy_signal():
    loaded = _fresh_modules("import railmodal.oma.analysis, railmodal.cli.oma")
    assert "scipy.signal" not in loaded


def test_version_imports_neither_rich_nor_numpy():
    loaded = _fresh_modules(
        "from railmodal.cli import main\ntry:\n    main(['--version'])\nexcept SystemExit:\n"
        "    pass"
    )
    assert not {m for m in loaded if m.split(".")[0] in ("rich", "numpy")}


def test_require_names_the_extra():
    assert require("json", "io") is json
    with pytest.raises(MissingDependencyError, match=r"pip install 'railmodal\[fem\]'") as e:
        require("railmodal_no_such_module", "fem", "the FE mesher", source="frame.yaml")
    assert isinstance(e.value, InputError) and isinstance(e.value, ImportError)
    assert str(e.value).startswith("frame.yaml: the FE mesher needs the optional package")


@pytest.fixture(scope="module")
def oma_result():
    from railmodal.oma import OmaSettings, operational_modal_analysis
    from railmodal.oma.synthetic import AmbientSettings, ambient_accelerations, bogie_frame_model

    record = ambient_accelerations(
        bogie_frame_model(6, rng=0), AmbientSettings(duration_s=20.0), rng=3
    )
    return operational_modal_analysis(
        record, settings=OmaSettings(method="ssi", fmin_hz=30.0, fmax_hz=130.0)
    )


def test_oma_result_to_json_matches_to_dict(oma_result, tmp_path):
    text = oma_result.to_json(tmp_path / "modes.json")
    document = json.loads(text)
    assert document == json.loads((tmp_path / "modes.json").read_text())
    assert [m["frequency_hz"] for m in document["modes"]] == pytest.approx(
        list(oma_result.modes.frequencies_hz), rel=1e-15
    )


def test_oma_result_to_dataframe(oma_result):
    pytest.importorskip("pandas")
    frame = oma_result.to_dataframe()
    assert len(frame) == len(oma_result.modes)
    np.testing.assert_array_equal(frame["frequency_hz"], oma_result.modes.frequencies_hz)
    np.testing.assert_array_equal(frame["damping_ratio"], oma_result.modes.damping_ratios)


def test_oma_result_plot_stabilization_writes_a_png(oma_result, tmp_path):
    pytest.importorskip("matplotlib")
    path = tmp_path / "diagram.png"
    oma_result.plot_stabilization(path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fe_config_builtin_frame_is_the_template(tmp_path):
    from click.testing import CliRunner

    from railmodal.cli import cli
    from railmodal.fem import FEConfig

    template = CliRunner().invoke(cli, ["fem", "template"], catch_exceptions=False).output
    path = tmp_path / "frame.yaml"
    path.write_text(template)
    assert FEConfig.from_file(path) == FEConfig.builtin_frame()
    assert FEConfig.builtin_frame().frame is not None


def test_fe_config_from_file_names_the_file(tmp_path):
    from railmodal.fem import FEConfig

    path = tmp_path / "bad.yaml"
    path.write_text("material: {youngs_modulus_pa: 2.0e11}\n")
    with pytest.raises(InputError, match=r"bad\.yaml"):
        FEConfig.from_file(path)
