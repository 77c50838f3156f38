"""File input and output: readers, writers, configuration loaders and atomic replacement.

This layer may import the numerical core; the core never imports it. One module per kind
of input: :mod:`~railmodal.io.readers` (recordings, one reader per format),
:mod:`~railmodal.io.config` (YAML/TOML parsing and validation), :mod:`~railmodal.io.vehicle`
(vehicle parameter files), :mod:`~railmodal.io.fe_config` (FE configurations and their mesh
files), :mod:`~railmodal.io.plan` (frequency plans and their mode files),
:mod:`~railmodal.io.results` (mode sets as JSON/CSV) and :mod:`~railmodal.io.writers`. The
names below are imported on first use.
"""

from railmodal._lazy import lazy_exports

_EXPORTS = {
    "atomic": ("atomic_write", "atomic_write_bytes", "atomic_write_text"),
    "fe_config": ("builtin_frame_config", "load_fe_config"),
    "plan": ("load_plan_file",),
    "readers": ("read_recording",),
    "results": ("read_modeset", "write_json", "write_modeset_csv", "write_modeset_json"),
    "writers": ("write_recording",),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS, globals())
