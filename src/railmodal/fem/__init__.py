"""Finite-element modal analysis of solid structures (the bogie frame by default).

Modules, one concept each: :mod:`~railmodal.fem.elements` (reference elements and
quadrature), :mod:`~railmodal.fem.mesh` (meshes: gmsh, meshio import, node orders),
:mod:`~railmodal.fem.geometry` (the parametric frame), :mod:`~railmodal.fem.assembly`
(stiffness and mass), :mod:`~railmodal.fem.boundary` (supports, springs, coupled masses),
:mod:`~railmodal.fem.solve` (shift-invert Lanczos), :mod:`~railmodal.fem.describe`
(effective masses, labels, sensor shapes, VTU fields), :mod:`~railmodal.fem.analysis`
(configured model, states and their comparison), :mod:`~railmodal.fem.config` (the YAML
schema) and :mod:`~railmodal.fem.calculix` (CalculiX decks for cross-checks).
"""
