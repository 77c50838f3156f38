"""Finite-element modal analysis of solid structures (the bogie frame by default).

Workflow::

    from railmodal.fem import FEConfig, build_model, solve_state
    config = FEConfig.builtin_frame()          # or FEConfig.from_file("frame.yaml")
    model = build_model(config)
    free = solve_state(model, "free")          # FEModeResult: frequencies_hz, shapes, ...

Modules, one concept each: :mod:`~railmodal.fem.elements` (reference elements and
quadrature), :mod:`~railmodal.fem.mesh` (meshes: gmsh, meshio import, node orders),
:mod:`~railmodal.fem.geometry` (the parametric frame), :mod:`~railmodal.fem.assembly`
(stiffness and mass), :mod:`~railmodal.fem.boundary` (supports, springs, coupled masses),
:mod:`~railmodal.fem.solve` (shift-invert Lanczos), :mod:`~railmodal.fem.describe`
(effective masses, labels, sensor shapes, VTU fields), :mod:`~railmodal.fem.analysis`
(configured model, states and their comparison) and :mod:`~railmodal.fem.config` (the YAML
schema). CalculiX decks for cross-checks are written by :mod:`railmodal.peers.calculix`.
The names below are imported on first use.
"""

from railmodal._lazy import lazy_exports

_EXPORTS = {
    "analysis": (
        "FEModeResult",
        "FEModel",
        "StateComparison",
        "build_model",
        "compare_states",
        "solve_state",
    ),
    "config": ("FEConfig", "FrameConfig"),
    "geometry": ("FrameParameters",),
    "mesh": ("SolidMesh", "box_mesh", "frame_mesh", "read_mesh"),
    "solve": ("EigenSolution", "solve_modes"),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS, globals())
