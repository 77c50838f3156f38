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

from typing import TYPE_CHECKING

from railmodal._lazy import lazy_exports

if TYPE_CHECKING:
    from railmodal.fem.analysis import (
        FEModel,
        FEModeResult,
        StateComparison,
        build_model,
        compare_states,
        solve_state,
    )
    from railmodal.fem.config import FEConfig, FrameConfig
    from railmodal.fem.geometry import FrameParameters
    from railmodal.fem.mesh import SolidMesh, box_mesh, frame_mesh, read_mesh
    from railmodal.fem.solve import EigenSolution, solve_modes

_EXPORTS = {
    "FEModel": "railmodal.fem.analysis",
    "FEModeResult": "railmodal.fem.analysis",
    "StateComparison": "railmodal.fem.analysis",
    "build_model": "railmodal.fem.analysis",
    "compare_states": "railmodal.fem.analysis",
    "solve_state": "railmodal.fem.analysis",
    "FEConfig": "railmodal.fem.config",
    "FrameConfig": "railmodal.fem.config",
    "FrameParameters": "railmodal.fem.geometry",
    "SolidMesh": "railmodal.fem.mesh",
    "box_mesh": "railmodal.fem.mesh",
    "frame_mesh": "railmodal.fem.mesh",
    "read_mesh": "railmodal.fem.mesh",
    "EigenSolution": "railmodal.fem.solve",
    "solve_modes": "railmodal.fem.solve",
}
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
__all__ = [
    "EigenSolution",
    "FEConfig",
    "FEModeResult",
    "FEModel",
    "FrameConfig",
    "FrameParameters",
    "SolidMesh",
    "StateComparison",
    "box_mesh",
    "build_model",
    "compare_states",
    "frame_mesh",
    "read_mesh",
    "solve_modes",
    "solve_state",
]
