"""FE modal analysis of a configured structure: build once, solve per state and load.

States
------
``free``
    The bare structure: no supports, springs or masses; its six rigid-body modes are
    reported and skipped.
``constrained``
    Supports, grounded springs (at the chosen load condition) and coupled masses.

Partial states (springs only, masses only) are used by :func:`compare_states` to show the
part each boundary condition contributes to a frequency shift. Modes in which more than
half of the strain energy sits in the grounded springs are *suspension modes* (the frame
moving on its springs) and are listed apart from the elastic modes.
"""

from __future__ import annotations

import functools
import itertools
import os
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from railmodal.errors import InputError
from railmodal.fem.assembly import Material, SystemMatrices, assemble
from railmodal.fem.boundary import (
    Equipment,
    MeshRegion,
    attach_equipment,
    constraint_transformation,
    fixed_dofs,
    select_faces,
    spring_matrix,
)
from railmodal.fem.config import FEConfig, FrameConfig, SelectConfig
from railmodal.fem.describe import Sensor, effective_masses, label_modes, sensor_shapes
from railmodal.fem.mesh import SolidMesh, frame_mesh
from railmodal.fem.solve import solve_modes
from railmodal.fem.suspension import GRAVITY_M_S2, AirSpring, LoadCase, RubberSpring, SpringState
from railmodal.fem.tracking import TrackedPath
from railmodal.modal import Mode, ModeSet
from railmodal.progress import ProgressCallback, report

__all__ = [
    "FEModeResult",
    "FEModel",
    "Sensitivity",
    "StateComparison",
    "build_model",
    "compare_states",
    "frame_modeset",
    "sensitivities",
    "solve_state",
]


def _selection(cfg: SelectConfig) -> MeshRegion:
    return MeshRegion(surface=cfg.surface, node_set=cfg.node_set, box=cfg.box)


def _at_load(per_load: dict[str, sp.csr_matrix], load: str | None) -> sp.csr_matrix | None:
    """Return the matrix of ``load`` in a per-load table, else its ``"*"`` entry, else None."""
    if load is not None and load in per_load:
        return per_load[load]
    return per_load.get("*")


@dataclass(frozen=True)
class FEModel:
    """A meshed, assembled structure with its boundary-condition matrices.

    Attributes
    ----------
    mesh : SolidMesh
        The mesh (m).
    system : SystemMatrices
        K (N/m) and M (kg) of the bare structure.
    fixed : ndarray of int
        DOFs fixed by the supports.
    springs : list of (name, dict load → csr_matrix)
        Grounded spring stiffness (N/m) per load condition (``"*"`` = every load).
    spring_parts : list of (name, direction, dict load → csr_matrix)
        The same split by direction (``x``, ``y``, ``z``), for sensitivities.
    suspension_states : dict name → dict load → SpringState
        Preload, pressure and stiffness of the physical suspension elements.
    sprung_mass_kg : float
        Bogie mass (kg) carried by the primary springs besides the carbody share.
    masses : list of (name, csr_matrix)
        Mass matrices (kg) of the lumped masses on the extended DOF vector (size
        ``n_total``).
    sensors : list of Sensor
        Sensor points for the mode sets.
    config : FEConfig
        The validated configuration.
    equipment : list of Equipment
        The lumped masses with their attachment (``springs``, ``rbe2``, ``rbe3``); a
        ``springs`` or ``rbe2`` body adds six DOFs after the structure's
        (:class:`railmodal.fem.boundary.Equipment`).
    """

    mesh: SolidMesh
    system: SystemMatrices
    fixed: np.ndarray
    springs: list[tuple[str, dict[str, sp.csr_matrix]]]
    masses: list[tuple[str, sp.csr_matrix]]
    sensors: list[Sensor]
    config: FEConfig
    spring_parts: list[tuple[str, str, dict[str, sp.csr_matrix]]] = field(default_factory=list)
    suspension_states: dict[str, dict[str, SpringState]] = field(default_factory=dict)
    sprung_mass_kg: float = 0.0
    equipment: list[Equipment] = field(default_factory=list)

    @property
    def n_total(self) -> int:
        """Number of DOFs: the structure's plus six per ``springs`` / ``rbe2`` body."""
        return self.mesh.n_dof + 6 * sum(e.body is not None for e in self.equipment)

    def pad(self, matrix: sp.spmatrix) -> sp.csr_matrix:
        """Extend a structure-sized matrix by zero body rows and columns.

        Parameters
        ----------
        matrix : sparse matrix, shape (n_dof, n_dof)
            A stiffness (N/m) or mass (kg) matrix on the structure's DOFs
            (``mesh.n_dof``, node-major x, y, z).

        Returns
        -------
        scipy.sparse.csr_matrix, shape (n_total, n_total)
            ``matrix`` with zero rows and columns appended for the bodies' DOFs.
        """
        extra = self.n_total - matrix.shape[0]
        if extra == 0:
            return sp.csr_matrix(matrix)
        return sp.block_diag([matrix, sp.csr_matrix((extra, extra))], format="csr")

    def link_stiffness(self) -> sp.csr_matrix | None:
        """Return the summed stiffness of the ``springs`` attachments' links.

        Returns
        -------
        scipy.sparse.csr_matrix or None
            Link stiffness (N/m), shape (n_total, n_total); None without ``springs``
            attachments.
        """
        links = [e.links for e in self.equipment if e.links is not None]
        return sp.csr_matrix(sum(links[1:], links[0])) if links else None

    def attachments(self) -> dict[str, str]:
        """Return the attachment kind of each lumped mass.

        Returns
        -------
        dict of str to str
            Mass name → ``springs``, ``rbe2`` or ``rbe3``, e.g. ``{"motor front": "springs"}``.
        """
        return {e.name: e.kind for e in self.equipment}

    @property
    def loads(self) -> list[str]:
        """Load conditions of the springs."""
        return self.config.loads()

    def spring_stiffness(self, load: str | None) -> sp.csr_matrix:
        """Return the sum of the grounded spring matrices at one load condition.

        Parameters
        ----------
        load : str or None
            Load condition (``AW0``...); None is allowed only when no spring depends on it.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (n_dof, n_dof)
            Spring stiffness (N/m) on the structure's DOFs.

        Raises
        ------
        InputError
            A spring depends on the load condition and ``load`` is None or not one of its.
        """
        n = self.mesh.n_dof
        total = sp.csr_matrix((n, n))
        for name, per_load in self.springs:
            if "*" in per_load:
                total = total + per_load["*"]
            elif load is None:
                raise InputError(
                    f"spring '{name}' depends on the load condition; choose one "
                    f"of {sorted(per_load)}"
                )
            elif load not in per_load:
                raise InputError(
                    f"spring '{name}' has no stiffness for load condition "
                    f"'{load}' (has: {sorted(per_load)})"
                )
            else:
                total = total + per_load[load]
        return total

    def lumped_mass(self) -> sp.csr_matrix:
        """Return the sum of the lumped-mass matrices.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (n_total, n_total)
            Mass (kg) and rotary inertia (kg·m²) of the equipment on the extended DOFs.
        """
        n = self.n_total
        total = sp.csr_matrix((n, n))
        for _, mm in self.masses:
            total = total + mm
        return total


#: Bar wave speed sqrt(E/ρ) (m/s) bounds of solids: soft elastomers ≈ 10 m/s, diamond
#: ≈ 18 000 m/s; a factor 5 of margin above.
WAVE_SPEED_RANGE_M_S = (1.0, 1.0e5)


def check_material(
    youngs_modulus_pa: float, density_kg_m3: float, source: str | None = None
) -> None:
    """Refuse a material whose bar wave speed sqrt(E/ρ) (m/s) no solid has.

    Parameters
    ----------
    youngs_modulus_pa : float
        Young's modulus E (Pa).
    density_kg_m3 : float
        Density ρ (kg/m³).
    source : str or None, optional
        Configuration file name, prefixed to the error message.

    Raises
    ------
    InputError
        One line naming E, ρ and the range.
    """
    c = float(np.sqrt(youngs_modulus_pa / density_kg_m3))
    lo, hi = WAVE_SPEED_RANGE_M_S
    if not (np.isfinite(c) and lo <= c <= hi):
        raise InputError(
            f"youngs_modulus_pa {youngs_modulus_pa:g} Pa with density_kg_m3 "
            f"{density_kg_m3:g} kg/m³ is out of physical range (wave speed sqrt(E/ρ) = "
            f"{c:.3g} m/s; solids lie between {lo:g} and {hi:g} m/s)",
            source=source,
            field="material",
        )


def mesh_frame_config(
    frame: FrameConfig, write_to: str | os.PathLike[str] | None = None
) -> SolidMesh:
    """Mesh the built-in frame from its configuration section.

    The element-count estimate is checked first
    (:func:`railmodal.fem.geometry.check_mesh_size`).

    Parameters
    ----------
    frame : FrameConfig
        The ``frame`` section (lengths in m, mesh time limit in s).
    write_to : str or path-like or None, optional
        Where to write the mesh (Abaqus ``.inp``); None writes nothing.

    Returns
    -------
    SolidMesh
        The tetrahedral mesh (m).
    """
    from railmodal.fem.geometry import FrameParameters

    params = frame.model_dump()
    order = params.pop("element_order")
    max_elements = params.pop("max_elements")
    limit = params.pop("mesh_time_limit_s")
    return frame_mesh(
        FrameParameters(**params),
        order=order,
        write_to=write_to,
        max_elements=max_elements,
        time_limit_s=limit,
    )


def build_model(
    cfg: FEConfig,
    source: str | None = None,
    progress: ProgressCallback | None = None,
    mesh: SolidMesh | None = None,
) -> FEModel:
    """Mesh, assemble and prepare the boundary conditions of an FE configuration.

    Parameters
    ----------
    cfg : FEConfig
        The validated configuration (SI units).
    source : str or None, optional
        The configuration file name, prefixed to error messages.
    progress : ProgressCallback or None, optional
        Receives the assembly's progress.
    mesh : SolidMesh or None, optional
        A ready mesh (m), replacing the configuration's mesh/frame. A configuration naming
        a mesh file needs it (the file is read by
        :func:`railmodal.io.fe_config.build_fe_model`, which calls this).

    Returns
    -------
    FEModel
        The assembled structure with its supports, springs, suspension states and masses.

    Raises
    ------
    InputError
        A selection matches nothing, the material is unphysical, or ``cfg`` names a mesh
        file and no ``mesh`` is given.
    """
    if mesh is not None:
        pass
    elif cfg.mesh is not None:
        raise InputError(
            "names a mesh file: read it with railmodal.io.fe_config."
            "read_config_mesh and pass it as mesh",
            source=source,
            field="mesh",
        )
    elif cfg.frame is None:  # the schema asks for exactly one of mesh and frame
        raise InputError("gives neither mesh nor frame", source=source, field="frame")
    else:
        try:
            mesh = mesh_frame_config(cfg.frame)
        except InputError as exc:
            raise InputError(exc.detail, source=source, field=exc.field) from None
    mat = cfg.material
    check_material(mat.youngs_modulus_pa, mat.density_kg_m3, source=source)
    material = Material(mat.youngs_modulus_pa, mat.poisson_ratio, mat.density_kg_m3)
    fixed = [np.zeros(0, dtype=np.int64)]
    for i, s in enumerate(cfg.supports):
        where = f"supports[{i}].select"
        try:
            fixed.append(fixed_dofs(mesh, _selection(s.select), s.fix, field=where))
        except InputError as exc:
            raise InputError(exc.detail, source=source, field=where) from None
    springs, parts = [], []

    def add_spring(
        name: str, faces: np.ndarray, table: dict[str, tuple[float, float, float]]
    ) -> None:
        per_dir = {
            d: {
                k: spring_matrix(mesh, faces, [v[i] if j == i else 0.0 for j in range(3)])
                for k, v in table.items()
            }
            for i, d in enumerate("xyz")
        }
        for d in "xyz":
            parts.append((name, d, per_dir[d]))
        springs.append(
            (name, {k: per_dir["x"][k] + per_dir["y"][k] + per_dir["z"][k] for k in table})
        )

    for i, spring in enumerate(cfg.springs):
        where = f"springs[{i}].select"
        try:
            faces = select_faces(mesh, _selection(spring.select), field=where)
        except InputError as exc:
            raise InputError(exc.detail, source=source, field=where) from None
        table = (
            {"*": spring.stiffness_n_per_m}
            if spring.stiffness_n_per_m is not None
            else dict(spring.stiffness_by_load_n_per_m or {})
        )
        name = spring.name or (spring.select.surface or spring.select.node_set or f"spring {i + 1}")
        add_spring(name, faces, table)
    suspension_faces = []
    for i, e in enumerate(cfg.suspension):
        where = f"suspension[{i}].select"
        try:
            suspension_faces.append(select_faces(mesh, _selection(e.select), field=where))
        except InputError as exc:
            raise InputError(exc.detail, source=source, field=where) from None
    n_total = mesh.n_dof + 6 * sum(m.attachment != "rbe3" for m in cfg.masses)
    equipment: list[Equipment] = []
    offset = mesh.n_dof
    for i, mcfg in enumerate(cfg.masses):
        where = f"masses[{i}].attach"
        try:
            faces = select_faces(mesh, _selection(mcfg.attach), field=where)
            name = mcfg.name or (mcfg.attach.surface or f"mass {i + 1}")
            equipment.append(
                attach_equipment(
                    mesh,
                    faces,
                    name,
                    mcfg.mass_kg,
                    mcfg.inertia_kg_m2,
                    mcfg.position_m,
                    mcfg.attachment,
                    n_total=n_total,
                    body_offset=offset,
                    link_stiffness_n_per_m=mcfg.link_stiffness_n_per_m,
                )
            )
        except InputError as exc:
            raise InputError(exc.detail, source=source, field=where) from None
        offset += 6 if mcfg.attachment != "rbe3" else 0
    masses = [(e.name, e.mass) for e in equipment]
    sensors = [Sensor(s.name, s.position_m, tuple(s.directions)) for s in cfg.sensors]
    # assemble last: selections are checked before the expensive part
    system = assemble(mesh, material, backend=cfg.solver.assembly, progress=progress)
    states: dict[str, dict[str, SpringState]] = {}
    sprung = 0.0
    if cfg.suspension:
        states, sprung = suspension_states(cfg, system, mesh)
        for e, faces in zip(cfg.suspension, suspension_faces, strict=True):
            add_spring(
                e.name, faces, {load: st.stiffness_n_per_m for load, st in states[e.name].items()}
            )
    return FEModel(
        mesh=mesh,
        system=system,
        fixed=np.unique(np.concatenate(fixed)),
        springs=springs,
        masses=masses,
        sensors=sensors,
        config=cfg,
        spring_parts=parts,
        suspension_states=states,
        sprung_mass_kg=sprung,
        equipment=equipment,
    )


def structure_mass_kg(system: SystemMatrices, mesh: SolidMesh) -> float:
    """Return the mass of the meshed structure, ``1ᵀ M 1`` over the x DOFs.

    Parameters
    ----------
    system : SystemMatrices
        The assembled matrices (mass in kg).
    mesh : SolidMesh
        The mesh (DOFs node-major x, y, z).

    Returns
    -------
    float
        Mass (kg).
    """
    ones = np.zeros(mesh.n_dof)
    ones[0::3] = 1.0
    return float(ones @ (system.mass @ ones))


def suspension_states(
    cfg: FEConfig, system: SystemMatrices, mesh: SolidMesh
) -> tuple[dict[str, dict[str, SpringState]], float]:
    """Return the preload and stiffness of every suspension element in every load condition.

    The carbody (tare + passengers, ``vehicle_load``) is shared equally by the air springs
    of ``bogies_per_car`` bogies (those of this configuration, repeated per bogie); each
    rubber spring carries an equal share of the bogie's carbody share plus the sprung
    bogie mass (``bogie_sprung_mass_kg``, default: the meshed structure plus the lumped
    masses). Gravity is :data:`railmodal.fem.suspension.GRAVITY_M_S2` (m/s²).

    Parameters
    ----------
    cfg : FEConfig
        The configuration, with ``suspension`` and ``vehicle_load`` sections (kg, Hz).
    system : SystemMatrices
        The bare structure's matrices (mass in kg), for the default sprung mass.
    mesh : SolidMesh
        The mesh (m).

    Returns
    -------
    states : dict of str to dict of str to SpringState
        ``{element name: {load condition: SpringState}}`` (N/m, N, Pa).
    sprung_mass_kg : float
        The sprung bogie mass (kg) the rubber springs carry besides the carbody share.

    Raises
    ------
    InputError
        ``cfg`` has no ``vehicle_load`` section.
    """
    vl = cfg.vehicle_load
    if vl is None:  # the schema asks for it with suspension elements
        raise InputError("suspension elements need a vehicle_load section", field="vehicle_load")
    air = [(e.name, e.air_spring) for e in cfg.suspension if e.air_spring is not None]
    rubber = [(e.name, e.rubber) for e in cfg.suspension if e.rubber is not None]
    sprung = (
        vl.bogie_sprung_mass_kg
        if vl.bogie_sprung_mass_kg is not None
        else structure_mass_kg(system, mesh) + sum(m.mass_kg for m in cfg.masses)
    )
    out: dict[str, dict[str, SpringState]] = {e.name: {} for e in cfg.suspension}
    for load, n in vl.passengers.items():
        case = LoadCase(load, n, vl.passenger_mass_kg)
        carbody = vl.carbody_tare_mass_kg + case.payload_kg
        per_bogie = carbody / vl.bogies_per_car
        for name, a in air:
            share = per_bogie / len(air)
            air_model = AirSpring(
                a.effective_area_m2,
                a.effective_area_slope_m,
                a.bag_volume_m3,
                a.reservoir_volume_m3,
                a.polytropic_exponent,
                a.orifice_time_constant_s,
                a.lateral_stiffness_per_pa_m,
                a.lateral_stiffness_at_zero_n_per_m,
            )
            out[name][load] = air_model.state(
                share * GRAVITY_M_S2, vl.evaluation_frequency_hz, share
            )
        for name, r in rubber:
            rubber_model = RubberSpring(
                r.initial_stiffness_n_per_m,
                r.limit_deflection_m,
                r.shear_exponent,
                r.dynamic_ratio,
                r.loss_factor,
            )
            load_n = (per_bogie + sprung) * GRAVITY_M_S2 / len(rubber)
            out[name][load] = rubber_model.state(load_n)
    return out, float(sprung)


@dataclass(frozen=True)
class FEModeResult:
    """Modes of one state of the structure.

    Attributes
    ----------
    state : str
        ``free``, ``constrained``, ``springs only`` or ``masses only``.
    load : str or None
        Load condition of the springs.
    frequencies_hz : ndarray
        Elastic modes (Hz), ascending.
    vectors : ndarray, shape (n_dof, n_modes)
        Mass-normalised shapes (normalised with the equipment bodies' DOFs, which are
        then dropped: the structure's DOFs only).
    labels : list of str
        Deformation-pattern labels.
    effective_mass : ndarray, shape (n_modes, 6)
        Effective masses: x, y, z (kg), rx, ry, rz (kg·m²).
    total_mass : ndarray, shape (6,)
        Total mass (kg) and moments of inertia (kg·m²) they sum to over all modes.
    rigid_body_frequencies_hz : ndarray
        Rigid-body modes skipped (free structure).
    suspension_frequencies_hz : ndarray
        Suspension modes (spring energy share > 0.5) skipped.
    n_dof : int
        DOFs of the model (before eliminating fixed DOFs).
    modeset : ModeSet
        Shapes at the sensor coordinates (``"S01.z"``).
    factorization : str
        The sparse factorization the eigensolver used (``cholmod``, ``pardiso``, ``scipy``).
    timings_s : dict
        Solver timings (s).
    notes : tuple of str
        Remarks on the solve (fewer modes found than asked, a constrained state that is
        free).
    """

    state: str
    load: str | None
    frequencies_hz: np.ndarray
    vectors: np.ndarray
    labels: list[str]
    effective_mass: np.ndarray
    total_mass: np.ndarray
    rigid_body_frequencies_hz: np.ndarray
    suspension_frequencies_hz: np.ndarray
    n_dof: int
    modeset: ModeSet
    factorization: str = ""
    timings_s: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        """Return the result as a JSON-ready document.

        Returns
        -------
        dict
            ``state``, ``load``, ``n_dof``, ``rigid_body_modes`` and
            ``suspension_modes_hz`` (Hz), ``total_mass_kg`` (kg, kg·m²), ``modes``
            (``[{frequency_hz, label, effective_mass_kg}]``), ``sensor_modes``,
            ``factorization``, ``timings_s`` (s) and ``notes``.
        """
        return {
            "state": self.state,
            "load": self.load,
            "n_dof": self.n_dof,
            "rigid_body_modes": [float(f) for f in self.rigid_body_frequencies_hz],
            "suspension_modes_hz": [float(f) for f in self.suspension_frequencies_hz],
            "effective_mass_directions": [
                "x (kg)",
                "y (kg)",
                "z (kg)",
                "rx (kg m2)",
                "ry (kg m2)",
                "rz (kg m2)",
            ],
            "total_mass_kg": [float(v) for v in self.total_mass],
            "modes": [
                {
                    "frequency_hz": float(f),
                    "label": lab,
                    "effective_mass_kg": [float(v) for v in em],
                }
                for f, lab, em in zip(
                    self.frequencies_hz, self.labels, self.effective_mass, strict=True
                )
            ],
            "sensor_modes": self.modeset.to_dict(),
            "factorization": self.factorization,
            "timings_s": self.timings_s,
            "notes": list(self.notes),
        }


def solve_state(
    model: FEModel,
    state: str = "free",
    load: str | None = None,
    n_modes: int | None = None,
    springs: bool | None = None,
    masses: bool | None = None,
    progress: ProgressCallback | None = None,
) -> FEModeResult:
    """Solve the modes of a model in one state.

    Parameters
    ----------
    model : FEModel
        The assembled model.
    state : {"free", "constrained"}, optional
        The free structure, or with supports, springs and masses.
    load : str or None, optional
        The springs' load condition (default: the first declared).
    n_modes : int or None, optional
        Elastic modes wanted (default: the configuration's ``n_modes``).
    springs : bool or None, optional
        Override whether the grounded springs are included (partial states); None: as
        the state says.
    masses : bool or None, optional
        Override whether the lumped masses are included; None: as the state says.
        Supports are part of the constrained state only.
    progress : ProgressCallback or None, optional
        Receives the eigensolver's progress.

    Returns
    -------
    FEModeResult
        Elastic modes (Hz, mass-normalised shapes), with the rigid-body and suspension
        modes listed apart.

    Raises
    ------
    InputError
        Unknown ``state`` or ``load``.

    Examples
    --------
    A free–free steel bar, 2 m × 0.1 m × 0.1 m, in 16 quadratic hexahedra: its first
    bending frequency against Euler–Bernoulli, f₁ = (4.730)² / (2π L²) · √(EI / ρA), which
    the solid model undercuts slightly by shear and rotary inertia (Timoshenko); the square
    section bends alike in both planes.

    >>> import math
    >>> from railmodal.fem import FEConfig, box_mesh, build_model, solve_state
    >>> steel = {"youngs_modulus_pa": 2.06e11, "poisson_ratio": 0.3, "density_kg_m3": 7850}
    >>> config = FEConfig.model_validate({"mesh": "bar", "material": steel, "n_modes": 4})
    >>> model = build_model(config, mesh=box_mesh((2.0, 0.1, 0.1), (16, 1, 1)))
    >>> free = solve_state(model, "free")
    >>> f1 = 4.730**2 / (2 * math.pi * 2.0**2) * math.sqrt(2.06e11 * 0.1**2 / 12 / 7850)
    >>> bool(-0.015 < free.frequencies_hz[0] / f1 - 1 < 0.0)
    True
    >>> bool(abs(free.frequencies_hz[1] / free.frequencies_hz[0] - 1) < 1e-6)
    True
    """
    if state not in ("free", "constrained"):
        raise InputError(f"unknown state '{state}' (expected free or constrained)")
    cfg = model.config
    n_modes = n_modes or cfg.n_modes
    use_springs = (state == "constrained") if springs is None else springs
    use_masses = (state == "constrained") if masses is None else masses
    use_supports = state == "constrained"
    loads = model.loads
    if use_springs and load is None and loads:
        load = loads[0]
    if load is not None and loads and load not in loads:
        raise InputError(f"unknown load condition '{load}' (expected one of {loads})")
    k0, m0 = model.system.stiffness, model.system.mass
    n = model.mesh.n_dof
    ks = model.spring_stiffness(load) if use_springs and model.springs else None
    k = k0 + ks if ks is not None else k0
    m = m0
    fixed = model.fixed if use_supports else None
    transform = None
    bodies: list[tuple[float, float, float]] = []
    if use_masses and model.masses:
        # the extended vector: structure DOFs, then six per springs/rbe2 body
        k = model.pad(k)
        links = model.link_stiffness()
        if links is not None:
            k = k + links
        ks = model.pad(ks) if ks is not None else None
        m = model.pad(m0) + model.lumped_mass()
        bodies = [e.position_m for e in model.equipment if e.body is not None]
        transform = constraint_transformation(model.n_total, model.equipment, fixed)
    grounded = (fixed is not None and fixed.size > 0) or ks is not None
    n_extra = 0 if grounded else 6
    notes: list[str] = []
    if state == "constrained" and not grounded:
        notes.append(
            "the constrained state has no supports and no grounded springs: it is "
            "free (rigid-body modes skipped)"
            + (", with the coupled masses" if use_masses and model.masses else "")
        )
    n_susp = 6 if ks is not None else 0
    solve = functools.partial(
        solve_modes,
        band_hz=cfg.band_hz,
        n_rigid_expected=n_extra,
        shift_hz=cfg.solver.shift_hz,
        factorization=cfg.solver.factorization,
        threads=cfg.solver.threads,
        progress=progress,
    )
    if transform is None:
        sol = solve(k, m, n_modes + n_susp, fixed=fixed)
        f, v, rigid_f = sol.frequencies_hz, sol.vectors, sol.rigid_body_frequencies_hz
    else:
        # rbe2 ties (and the supports) eliminated exactly: u = T w
        sol = solve(
            sp.csr_matrix(transform.T @ k @ transform),
            sp.csr_matrix(transform.T @ m @ transform),
            n_modes + n_susp,
        )
        f, v, rigid_f = sol.frequencies_hz, transform @ sol.vectors, sol.rigid_body_frequencies_hz
    susp = np.zeros(f.size, dtype=bool)
    if ks is not None and f.size:
        es = np.einsum("ij,ij->j", v, ks @ v)
        et = np.einsum("ij,ij->j", v, k @ v)
        susp = es > 0.5 * et
    f_el, v_el = f[~susp], v[:, ~susp]
    if cfg.band_hz is None:
        f_el, v_el = f_el[:n_modes], v_el[:, :n_modes]
        if f_el.size < n_modes:
            n_free = model.mesh.n_dof - (0 if fixed is None else fixed.size)
            notes.append(
                f"{n_modes} elastic modes asked, {f_el.size} found: the model has "
                f"{n_free} free DOF"
                + (f", {int(susp.sum())} modes are suspension modes" if susp.any() else "")
                + (f", {rigid_f.size} rigid-body" if rigid_f.size else "")
            )
    labels = label_modes(model.mesh.points, m0, v_el[:n]) if f_el.size else []
    if use_masses and model.masses and f_el.size:
        # a mode whose kinetic energy sits mostly in one lumped mass is that mass on its mount
        shares = np.array([np.einsum("ij,ij->j", v_el, mm @ v_el) for _, mm in model.masses])
        for j in range(f_el.size):
            i = int(np.argmax(shares[:, j]))
            if shares[i, j] > 0.5:
                labels[j] = (
                    f"{model.masses[i][0]} on its mount "
                    f"({100 * shares[i, j]:.0f} % of kinetic energy)"
                )
            elif shares[:, j].sum() > 0.5:
                top = np.argsort(shares[:, j])[::-1][:2]
                parts = ", ".join(f"{model.masses[t][0]} {100 * shares[t, j]:.0f} %" for t in top)
                labels[j] = f"masses on their mounts ({parts} of kinetic energy)"
    eff, totals = effective_masses(model.mesh.points, m, v_el, bodies)
    v_el = v_el[:n]  # the structure's DOFs (the bodies' own are dropped from the result)
    coords, shapes = sensor_shapes(model.mesh, model.sensors, v_el)
    name = (
        state
        if springs is None and masses is None
        else (
            "springs only"
            if use_springs and not use_masses
            else "masses only"
            if use_masses and not use_springs
            else state
        )
    )
    modes = [
        Mode(
            frequency_hz=float(fj),
            damping_ratio=0.0,
            shape=shapes[:, j],
            label=labels[j],
            extra={"effective_mass_kg": [float(x) for x in eff[j]]},
        )
        for j, fj in enumerate(f_el)
    ]
    modeset = ModeSet(
        modes=tuple(modes),
        coordinates=coords,
        source="fem",
        metadata={
            "state": name,
            "load": load,
            "n_dof": model.mesh.n_dof,
            "mesh": model.mesh.source,
        },
    )
    return FEModeResult(
        state=name,
        load=load,
        frequencies_hz=f_el,
        vectors=v_el,
        labels=labels,
        effective_mass=eff,
        total_mass=totals,
        rigid_body_frequencies_hz=rigid_f,
        suspension_frequencies_hz=f[susp],
        n_dof=model.mesh.n_dof,
        modeset=modeset,
        factorization=sol.factorization,
        timings_s=sol.timings_s,
        notes=tuple(notes),
    )


@dataclass(frozen=True)
class Sensitivity:
    """Relative sensitivity of a mode to one boundary parameter: ``(∂f/f) / (∂p/p)``.

    For a spring stiffness k (matrix linear in k) it is ``φᵀ K_k φ / (2λ)`` (the share of
    the mode's strain energy in that spring, halved, ≥ 0); for a lumped mass m it is
    ``-φᵀ M_m φ / 2`` (≤ 0), φ mass-normalised.

    Attributes
    ----------
    parameter : str
        ``"primary springs z"``, ``"air springs y"``, ``"mass motor front"``...
    value : float
        The sensitivity (-).
    """

    parameter: str
    value: float


@dataclass(frozen=True)
class StateComparison:
    """Elastic modes of the free structure followed continuously through the boundary conditions.

    The tracking is :mod:`railmodal.fem.tracking`'s.

    The path: the bare structure → springs switched on (first load) → equipment masses
    switched on → the springs of each further load condition in turn. A *branch* is one
    continuous eigenvalue curve; rows ``0 … n_modes-1`` start as the free elastic modes,
    further branches entered the solved window along the path (suspension modes, a mass
    rocking on its mount).

    Attributes
    ----------
    labels : list of str
        Free-state label of each branch (``"entered at masses"`` for a branch born on the
        path).
    frequencies_hz : dict of str to ndarray
        Column (``free``, ``springs AW0``, ``constrained AW0``, ``constrained AW3``...) →
        frequency (Hz) of each branch there (NaN: not in the window).
    mac : dict of str to ndarray
        Lowest consecutive-step MAC of each branch up to that column.
    loads : list of str
        Load conditions compared.
    results : dict of str to FEModeResult
        The end states solved in full on their own: ``free`` and ``constrained`` at the
        first and the last load.
    end_labels : dict of str to list of str
        Label of each branch's shape in each constrained column.
    kinds : dict of str to list of str
        ``frame``, ``suspension`` or ``mass`` per branch and constrained column.
    sensitivities : dict of str to list of list of Sensitivity
        Per constrained column and branch, sorted by |value|, largest first.
    path : TrackedPath or None
        The tracked path (spectra, veerings, consistency).
    shape_match : ndarray of int
        Per free mode: the branch that carries its shape (springs-stage shape, best
        mass-weighted MAC among the frame modes) in the constrained state of the first
        load; -1 where no MAC ≥ 0.5. The masses can pass a shape to another branch at a
        veering; the load stage follows that branch.
    shape_mac : ndarray
        That MAC.
    reduction_error : float
        Largest relative difference of the frame modes of the reduced path from the full
        solves of the constrained states (-).
    stage_of_column : dict of str to int
        Path stage whose end is each constrained column (index into
        ``path.stage_vectors``).
    attachments : dict of str to str
        Attachment kind per lumped mass (``springs``, ``rbe2``, ``rbe3``).
    """

    labels: list[str]
    frequencies_hz: dict[str, np.ndarray]
    mac: dict[str, np.ndarray]
    loads: list[str]
    results: dict[str, FEModeResult] = field(default_factory=dict)
    end_labels: dict[str, list[str]] = field(default_factory=dict)
    kinds: dict[str, list[str]] = field(default_factory=dict)
    sensitivities: dict[str, list[list[Sensitivity]]] = field(default_factory=dict)
    path: TrackedPath | None = None
    shape_match: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    shape_mac: np.ndarray = field(default_factory=lambda: np.zeros(0))
    reduction_error: float = float("nan")
    stage_of_column: dict[str, int] = field(default_factory=dict)
    attachments: dict[str, str] = field(default_factory=dict)

    @property
    def n_free(self) -> int:
        """Number of branches that start as free elastic modes."""
        return int(np.sum(np.isfinite(self.frequencies_hz["free"])))

    def shape_frequencies(self, column: str) -> np.ndarray:
        """Return per free mode the frequency of the branch carrying its shape in a column.

        Parameters
        ----------
        column : str
            A column of :attr:`frequencies_hz` (``free``, ``springs AW0``,
            ``constrained AW3``...).

        Returns
        -------
        ndarray, shape (n_free,)
            Frequency (Hz); NaN where no branch carries the shape.
        """
        n = self.n_free
        f = self.frequencies_hz[column]
        if column in ("free", f"springs {self.loads[0]}"):
            return f[:n].copy()
        idx = self.shape_match[:n]
        return np.where(idx >= 0, f[np.maximum(idx, 0)], np.nan)

    def branch_contributions(self, load: str) -> dict[str, np.ndarray]:
        """Return the frequency shift of each free mode along its own branch, by stage.

        A branch is one continuous eigenvalue curve, with no jump to another mode. The
        parts: ``springs`` (the first load's grounded springs, ≥ 0), ``links`` (the stiff
        equipment links with the bodies still massless, ≥ 0; zero without ``springs``
        attachments), ``inertia`` (the equipment masses, ≤ 0), ``masses`` = links +
        inertia (the equipment stage), ``load`` (first load → ``load``, ≥ 0 for springs
        that stiffen with load) and ``total``. The signs follow from Hellmann–Feynman
        (dλ/ds = φᵀ(ΔK − λΔM)φ) on each stage; a branch may change shape at a veering,
        its frequency does not jump. NaN where the branch left the solved window.

        Parameters
        ----------
        load : str
            The load condition of the constrained end state.

        Returns
        -------
        dict of str to ndarray
            ``springs``, ``links``, ``inertia``, ``masses``, ``load``, ``total`` → shift
            (Hz) per free mode.
        """
        n = self.n_free
        first = self.loads[0]

        def at(col: str) -> np.ndarray:
            return self.frequencies_hz[col][:n]

        f0, fs, fc0 = at("free"), at(f"springs {first}"), at(f"constrained {first}")
        fl = at(f"links {first}") if f"links {first}" in self.frequencies_hz else fs
        fc = at(f"constrained {load}")
        return {
            "springs": fs - f0,
            "links": fl - fs,
            "inertia": fc0 - fl,
            "masses": fc0 - fs,
            "load": fc - fc0,
            "total": fc - f0,
        }

    def contributions(self, load: str) -> dict[str, np.ndarray]:
        """Return the frequency shift of each free mode's *shape* from free to constrained.

        This is the frame table's split: ``springs`` along its branch (the springs stage),
        ``masses`` to the branch carrying the shape at the end of the equipment stage
        (:attr:`shape_match`; where the shape changed branch at a veering this is the
        frequency difference between the two), ``load`` along that branch and ``total``.
        NaN where no constrained frame mode carries the shape.
        :meth:`branch_contributions` gives the split along each eigenvalue curve instead.

        Parameters
        ----------
        load : str
            The load condition of the constrained end state.

        Returns
        -------
        dict of str to ndarray
            ``springs``, ``masses``, ``load``, ``total`` → shift (Hz) per free mode.
        """
        first = self.loads[0]
        f0 = self.shape_frequencies("free")
        fs = self.shape_frequencies(f"springs {first}")
        fc0 = self.shape_frequencies(f"constrained {first}")
        fc = self.shape_frequencies(f"constrained {load}")
        return {"springs": fs - f0, "masses": fc0 - fs, "load": fc - fc0, "total": fc - f0}

    def veered_with(self, mode: int) -> list[str]:
        """Return the branches that veered with a free mode in the equipment stage.

        Those are the branches that veered, in the links or masses stage, with free mode
        ``mode``'s branch or with the branch carrying its shape at the end.

        Parameters
        ----------
        mode : int
            Index of the free mode (0-based).

        Returns
        -------
        list of str
            Short end label (first constrained state) and frequency of each, e.g.
            ``"1st bending 38.1 Hz"``; empty without a path.
        """
        if self.path is None:
            return []
        col = f"constrained {self.loads[0]}"
        mine = {mode, int(self.shape_match[mode])} - {-1}
        out: list[str] = []
        for v in self.path.veerings:
            if v.stage not in ("links", "masses") or not mine & set(v.branches):
                continue
            for b in v.branches:
                if b in mine:
                    continue
                lab = self.end_labels.get(col, [""] * (b + 1))[b]
                from railmodal.fem.describe import short_label

                text = f"{short_label(lab)} {self.frequencies_hz[col][b]:.1f} Hz"
                if lab and text not in out:
                    out.append(text)
        return out

    def veering_text(self, branch: int) -> str:
        """Return a one-line description of the veerings of a branch.

        Parameters
        ----------
        branch : int
            Branch index (0-based).

        Returns
        -------
        str
            ``"↔ 3 (masses, s = 0.42, 38.1/39.0 Hz)"`` per veering (partner numbered from
            1, stage, path parameter s, the two frequencies in Hz), joined by ``"; "``.
        """
        if self.path is None:
            return ""
        parts = []
        for v in self.path.veering_partners(branch):
            other = v.branches[1] if v.branches[0] == branch else v.branches[0]
            parts.append(
                f"↔ {other + 1} ({v.stage}, s = {v.s:.2f}, "
                f"{v.frequencies_hz[0]:.1f}/{v.frequencies_hz[1]:.1f} Hz)"
            )
        return "; ".join(parts)

    def first_frame_mode(self, load: str) -> int | None:
        """Return the branch of the lowest frame mode in the constrained state at one load.

        A frame mode is neither a suspension mode nor a mass on its mount.

        Parameters
        ----------
        load : str
            The load condition.

        Returns
        -------
        int or None
            Branch index, or None without a frame mode in the window.
        """
        col = f"constrained {load}"
        f = self.frequencies_hz[col]
        best = None
        for j, kind in enumerate(self.kinds.get(col, [])):
            if kind == "frame" and np.isfinite(f[j]) and (best is None or f[j] < f[best]):
                best = j
        return best


def matched_modes(
    ref: FEModeResult, other: FEModeResult, mass: sp.spmatrix, min_mac: float = 0.5
) -> tuple[np.ndarray, np.ndarray]:
    """Pair each mode of ``ref`` with the mode of ``other`` of best mass-weighted MAC.

    The MAC is weighted by ``φ_aᵀ M φ_b`` over the bare structure's mass matrix.

    Parameters
    ----------
    ref : FEModeResult
        The reference modes.
    other : FEModeResult
        The modes searched, on the same structure DOFs.
    mass : sparse matrix, shape (n_dof, n_dof)
        The bare structure's mass matrix (kg).
    min_mac : float, optional
        Smallest MAC (0–1) accepted as a match.

    Returns
    -------
    index : ndarray of int
        Column of ``other`` per ``ref`` mode, -1 where the best MAC is below ``min_mac``.
    mac : ndarray
        That best MAC (0–1).
    """
    n = ref.vectors.shape[1]
    if other.vectors.shape[1] == 0:
        return np.full(n, -1), np.zeros(n)
    cross = ref.vectors.T @ (mass @ other.vectors)
    na = np.einsum("ij,ij->j", ref.vectors, mass @ ref.vectors)
    nb = np.einsum("ij,ij->j", other.vectors, mass @ other.vectors)
    mac = cross**2 / np.outer(na, nb)
    best = mac.argmax(axis=1)
    score = mac[np.arange(n), best]
    return np.where(score >= min_mac, best, -1), score


def _match(
    ref: FEModeResult, other: FEModeResult, m0: sp.spmatrix
) -> tuple[np.ndarray, np.ndarray]:
    index, score = matched_modes(ref, other, m0)
    freq = np.where(index >= 0, other.frequencies_hz[np.maximum(index, 0)], np.nan)
    return freq.astype(float), score


def _kind_and_label(
    model: FEModel, vec: np.ndarray, ks: sp.spmatrix, k: sp.spmatrix, label: str
) -> tuple[str, str]:
    """Classify one constrained shape: suspension (spring strain energy > 1/2), a mass
    on its mount (one mass's kinetic energy > 1/2) or a frame mode."""
    et = float(vec @ (k @ vec))
    if et > 0 and float(vec @ (ks @ vec)) > 0.5 * et:
        return "suspension", "suspension mode (frame on its springs)"
    shares = [(float(vec @ (mm @ vec)), name) for name, mm in model.masses]
    for share, name in shares:
        if share > 0.5:
            return "mass", f"{name} on its mount ({100 * share:.0f} % of kinetic energy)"
    total = sum(share for share, _ in shares)
    if total > 0.5:
        top = ", ".join(f"{name} {100 * share:.0f} %" for share, name in sorted(shares)[::-1][:2])
        return "mass", f"masses on their mounts ({top} of kinetic energy)"
    return "frame", label


def _group(name: str, model: FEModel) -> str:
    """Parameter group of a spring: the suspension element's kind, else its name."""
    for e in model.config.suspension:
        if e.name == name:
            return "air springs" if e.air_spring is not None else "primary springs"
    return name


def sensitivities(
    model: FEModel, load: str | None, vec: np.ndarray, frequency_hz: float
) -> list[Sensitivity]:
    """Return the relative sensitivities of one mode to every spring group and lumped mass.

    Parameters
    ----------
    model : FEModel
        The model.
    load : str or None
        The springs' load condition.
    vec : ndarray, shape (n_dof,) or (n_total,)
        The mass-normalised mode shape (with the bodies' DOFs, if any).
    frequency_hz : float
        Its frequency (Hz).

    Returns
    -------
    list of Sensitivity
        One per spring group and direction, ``springs`` link and lumped mass, largest
        |value| first.
    """
    lam = (2 * np.pi * frequency_hz) ** 2
    acc: dict[str, float] = {}
    u = vec[: model.mesh.n_dof]
    for name, d, per_load in model.spring_parts:
        mat = _at_load(per_load, load)
        if mat is None or mat.nnz == 0:
            continue
        key = f"{_group(name, model)} {d}"
        acc[key] = acc.get(key, 0.0) + float(u @ (mat @ u)) / (2 * lam)
    if vec.size == model.n_total:
        for e in model.equipment:
            if e.links is not None:
                acc[f"links {e.name}"] = float(vec @ (e.links @ vec)) / (2 * lam)
    for name, mm in model.masses:
        if vec.size == mm.shape[0]:
            acc[f"mass {name}"] = -0.5 * float(vec @ (mm @ vec))
    out = [Sensitivity(k, v) for k, v in acc.items()]
    out.sort(key=lambda x: -abs(x.value))
    return out


def compare_states(
    model: FEModel,
    n_modes: int | None = None,
    loads: list[str] | None = None,
    steps: int = 24,
    min_shape_mac: float = 0.3,
    progress: ProgressCallback | None = None,
) -> StateComparison:
    """Free vs constrained per load, by continuous tracking along the boundary conditions.

    The path (:func:`railmodal.fem.tracking.track_modes`): the bare structure (supports,
    if any, held throughout) → springs at the first load switched on in ``steps`` steps →
    lumped masses switched on in ``steps`` steps → the springs of each further load.
    The path is solved in a reduced basis (:func:`railmodal.fem.reduction.reduced_basis`:
    bare-structure modes plus the static responses to every spring seat and mass mount),
    so a step costs a small dense eigensolve; each end state is also solved in full
    (``results``), and ``reduction_error`` gives the largest relative difference of the
    tracked frame modes from those full solves.

    Parameters
    ----------
    model : FEModel
        The model, without ``rbe2`` ties.
    n_modes : int or None, optional
        Free elastic modes followed (default: the configuration's ``n_modes``).
    loads : list of str or None, optional
        Load conditions compared, first to last (default: the model's).
    steps : int, optional
        Steps of the springs and masses stages (the further stages take fewer).
    min_shape_mac : float, optional
        Smallest mass-weighted MAC (0–1) of a shape match (:attr:`StateComparison.shape_match`).
    progress : ProgressCallback or None, optional
        Receives the tracking's and the solves' progress.

    Returns
    -------
    StateComparison
        The tracked branches, their frequencies (Hz) per column and the end states.

    Raises
    ------
    InputError
        The model has ``rbe2`` ties (a rigid constraint cannot be switched on in steps).
    """
    from railmodal.fem.describe import label_modes
    from railmodal.fem.reduction import project, reduced_basis
    from railmodal.fem.tracking import Stage, track_modes

    load_names: list[str | None] = list(loads) if loads is not None else list(model.loads) or [None]
    n_modes = n_modes or model.config.n_modes
    tied = [e.name for e in model.equipment if e.kind == "rbe2"]
    if tied:
        raise InputError(
            f"the state comparison switches the equipment on continuously; "
            f"an rbe2 tie ({', '.join(tied)}) is a rigid constraint that cannot "
            "be switched on in steps — use attachment: springs (whose stiff "
            "limit is rbe2) or rbe3",
            field="masses",
        )
    k0, m0 = model.system.stiffness, model.system.mass
    n = model.mesh.n_dof
    fixed = model.fixed if model.fixed.size else None
    first = load_names[0]
    ks = {load: model.spring_stiffness(load) for load in load_names}
    ml = model.lumped_mass()
    links = model.link_stiffness()
    patches = [
        patch
        for _, _, per in model.spring_parts
        if (patch := _at_load(per, first)) is not None and patch.nnz
    ]
    # what each attachment can apply to the structure: the links' seat forces, or the
    # rbe3 mass's inertia
    patches += [
        e.seat_stiffness if e.links is not None else e.mass[:n, :n] for e in model.equipment
    ]
    grounded = fixed is not None
    seats = [e.seat_condensed for e in model.equipment if e.seat_condensed is not None]
    basis = reduced_basis(
        k0,
        m0,
        model.mesh.points,
        patches,
        n_modes + 10,
        fixed=fixed,
        grounded=grounded,
        factorization=model.config.solver.factorization,
        stiffening=[sum(seats[1:], seats[0])] if seats else (),
    )
    n_body = model.n_total - n
    if n_body:  # the bodies' own DOFs join the basis as they are
        basis = np.block(
            [[basis, np.zeros((n, n_body))], [np.zeros((n_body, basis.shape[1])), np.eye(n_body)]]
        )
    pad = model.pad
    report(progress, "tracking", 0, 1)
    stages = [Stage(f"springs {first or '-'}", project(basis, pad(ks[first])), None, steps)]
    if links is not None:
        # the links first, with the bodies still massless (condensed exactly): the stiff
        # equipment stiffens its seats; then their mass
        stages.append(Stage("links", project(basis, links), None, max(4, steps // 2)))
    stages.append(Stage("masses", None, project(basis, ml), steps))
    off = len(stages) - 2  # 1 with a links stage
    for prev, load in itertools.pairwise(load_names):
        stages.append(
            Stage(
                f"{prev}→{load}", project(basis, pad(ks[load] - ks[prev])), None, max(4, steps // 3)
            )
        )
    n_window = n_modes + 3 * len(model.masses) + 10
    m_r = project(basis, pad(m0))
    path = track_modes(
        project(basis, pad(k0)),
        m_r,
        stages,
        n_modes,
        n_window=n_window,
        mac_mass=m_r,
        progress=progress,
    )
    path.start_vectors = basis @ path.start_vectors
    path.end_vectors = basis @ path.end_vectors
    path.stage_vectors = [basis @ v for v in path.stage_vectors]
    n_b = path.frequencies_hz.shape[1]
    tag = [load or "-" for load in load_names]
    freqs = {"free": path.at_stage_end(-1), f"springs {tag[0]}": path.at_stage_end(0)}
    if off:
        freqs[f"links {tag[0]}"] = path.at_stage_end(1)
    freqs[f"constrained {tag[0]}"] = path.at_stage_end(1 + off)
    stage_end = {f"constrained {tag[0]}": 1 + off}
    for i, load in enumerate(tag[1:]):
        freqs[f"constrained {load}"] = path.at_stage_end(2 + off + i)
        stage_end[f"constrained {load}"] = 2 + off + i
    macs: dict[str, np.ndarray] = {}
    for col in freqs:
        upto = {"free": 0, f"springs {tag[0]}": 1, f"links {tag[0]}": 2}.get(
            col, stage_end.get(col, 0) + 1
        )
        last = np.nonzero(path.stage_of_step <= upto - 1)[0][-1] if upto else 0
        block = path.consecutive_mac[: last + 1]
        seen = np.isfinite(block).any(axis=0)
        macs[col] = np.full(block.shape[1], np.nan)
        macs[col][seen] = np.nanmin(block[:, seen], axis=0)
    free_labels = label_modes(model.mesh.points, m0, path.start_vectors[:n, :n_modes])
    labels = list(free_labels) + [
        f"entered at {path.stage_names[path.stage_of_step[path.born[b]]]}"
        for b in range(n_modes, n_b)
    ]
    end_labels: dict[str, list[str]] = {}
    kinds: dict[str, list[str]] = {}
    sens: dict[str, list[list[Sensitivity]]] = {}
    for col, si in stage_end.items():
        load = load_names[tag.index(col.split(" ", 1)[1])]
        vecs = path.stage_vectors[si]
        k = pad(k0 + ks[load]) + (links if links is not None else 0)
        f = freqs[col]
        alive = [j for j in range(n_b) if np.isfinite(f[j])]
        shape_labels = dict(
            zip(
                alive,
                label_modes(model.mesh.points, m0, vecs[:n, alive]) if alive else [],
                strict=True,
            )
        )
        end_labels[col], kinds[col], sens[col] = [], [], []
        for j in range(n_b):
            if j not in shape_labels:
                end_labels[col].append("")
                kinds[col].append("")
                sens[col].append([])
                continue
            kind, lab = _kind_and_label(model, vecs[:, j], pad(ks[load]), k, shape_labels[j])
            end_labels[col].append(lab)
            kinds[col].append(kind)
            sens[col].append(sensitivities(model, load, vecs[:, j], float(f[j])))
    # the branch carrying each free mode's (springs-stage) shape at the first load
    col0 = f"constrained {tag[0]}"
    springs_vec = path.stage_vectors[0][:n, :n_modes]
    end_vec = path.stage_vectors[1 + off][:n]
    frame = [b for b in range(n_b) if kinds[col0][b] == "frame"]
    match = np.full(n_modes, -1)
    match_mac = np.zeros(n_modes)
    if frame:
        cross = springs_vec.T @ (m0 @ end_vec[:, frame])
        na = np.einsum("ij,ij->j", springs_vec, m0 @ springs_vec)
        nb = np.einsum("ij,ij->j", end_vec[:, frame], m0 @ end_vec[:, frame])
        mac = cross**2 / np.maximum(np.outer(na, nb), 1e-300)
        best = mac.argmax(axis=1)
        match_mac = mac[np.arange(n_modes), best]
        match = np.where(match_mac >= min_shape_mac, np.array(frame)[best], -1)
    results = {"free": solve_state(model, "free", n_modes=n_modes, progress=progress)}
    ends = [(load_names[0], tag[0])] + ([(load_names[-1], tag[-1])] if len(load_names) > 1 else [])
    for load, t in ends:
        results[f"constrained {t}"] = solve_state(
            model, "constrained", load=load, n_modes=n_window, progress=progress
        )
    # accuracy of the reduced path: its frame modes against the full solves
    errors = []
    for _, t in ends:
        full = np.sort(
            np.concatenate(
                [
                    results[f"constrained {t}"].suspension_frequencies_hz,
                    results[f"constrained {t}"].frequencies_hz,
                ]
            )
        )
        col = f"constrained {t}"
        for b in range(n_b):
            fb = freqs[col][b]
            if kinds[col][b] == "frame" and np.isfinite(fb) and fb <= full[-1]:
                errors.append(float(np.min(np.abs(full / fb - 1))))
    return StateComparison(
        labels=labels,
        frequencies_hz=freqs,
        mac=macs,
        loads=tag,
        results=results,
        end_labels=end_labels,
        kinds=kinds,
        sensitivities=sens,
        path=path,
        shape_match=match,
        shape_mac=match_mac,
        reduction_error=max(errors) if errors else float("nan"),
        stage_of_column=stage_end,
        attachments=model.attachments(),
    )


def frame_modeset(
    model: FEModel, comparison: StateComparison, load: str, min_mac: float = 0.3
) -> ModeSet:
    """The frame modes of the constrained state at ``load``, picked by continuous tracking.

    The frame modes are decided once, at the first load of ``comparison``: every branch
    of its path that is a frame mode at the end of that column (not a suspension mode, not
    a mass rocking on its mount). At a further load each of them is followed to the branch
    that carries its shape there — the largest mass-weighted MAC over the frame DOFs
    between the first load's shape and the shapes at ``load``, one branch per mode
    (Hungarian assignment over every branch in the window that is not a suspension mode),
    kept where that MAC ≥ ``min_mac``. So the same physical modes are listed in every
    state even where a frame mode mixes with an equipment mode between the loads: the
    energy rules of the kind (one mass or all masses > 1/2 of the kinetic energy) would
    drop a frame mode whose equipment share crosses 1/2 on the way (the demo's true frame:
    torsion at 39.9 Hz, 45 % of its kinetic energy in the equipment at AW0, 61 % at AW3,
    veering with a gearbox mode at 41.3 Hz).

    Parameters
    ----------
    model : FEModel
        The model ``comparison`` was computed on.
    comparison : StateComparison
        Its state comparison (:func:`compare_states`).
    load : str
        Load condition (one of ``comparison.loads``).
    min_mac : float
        Least MAC (-) between a mode's shape at the first load and at ``load``.

    Returns
    -------
    ModeSet
        Shapes at the sensor points and tracked frequencies (Hz) at ``load``, sorted by
        frequency, labelled by the shape at ``load``. Per mode ``extra``: ``branch``,
        ``branch_started_as`` (the free mode the branch started as, or the stage where it
        entered — at a veering a branch keeps its eigenvalue curve and takes its partner's
        shape, so the two can differ), ``branch_at_first_load``, ``mac_to_first_load``
        and ``kind_here`` (the energy rule's verdict at ``load``). ``metadata["not_followed"]``
        lists the first load's frame modes (Hz there) with no shape match at ``load``.
    """
    col = f"constrained {load}"
    if col not in comparison.stage_of_column or comparison.path is None:
        raise InputError(
            f"the comparison has no column '{col}' (has: {sorted(comparison.stage_of_column)})"
        )
    n = model.mesh.n_dof
    m0 = model.system.mass
    f = comparison.frequencies_hz[col]
    vecs = comparison.path.stage_vectors[comparison.stage_of_column[col]][:n]
    ref_col = f"constrained {comparison.loads[0]}"
    f_ref = comparison.frequencies_hz[ref_col]
    ref = [
        b
        for b, kind in enumerate(comparison.kinds[ref_col])
        if kind == "frame" and np.isfinite(f_ref[b])
    ]
    not_followed: list[float] = []
    if col == ref_col:
        pairs = [(b, b, 1.0) for b in ref]
    else:
        from scipy.optimize import linear_sum_assignment

        ref_vecs = comparison.path.stage_vectors[comparison.stage_of_column[ref_col]][:n, ref]
        alive = [
            b
            for b, kind in enumerate(comparison.kinds[col])
            if kind in ("frame", "mass") and np.isfinite(f[b])
        ]
        here = vecs[:, alive]
        cross = ref_vecs.T @ (m0 @ here)
        na = np.einsum("ij,ij->j", ref_vecs, m0 @ ref_vecs)
        nb = np.einsum("ij,ij->j", here, m0 @ here)
        mac = cross**2 / np.maximum(np.outer(na, nb), 1e-300)
        rows, cols = linear_sum_assignment(-mac) if alive and ref else ([], [])
        pairs = []
        for i, j in zip(rows, cols, strict=True):
            if mac[i, j] >= min_mac:
                pairs.append((alive[j], ref[i], float(mac[i, j])))
        followed = {ref[i] for i, j in zip(rows, cols, strict=True) if mac[i, j] >= min_mac}
        not_followed = [float(f_ref[b]) for b in ref if b not in followed]
    pairs.sort(key=lambda p: f[p[0]])
    chosen = [p[0] for p in pairs]
    coords, shapes = sensor_shapes(model.mesh, model.sensors, vecs[:, chosen])
    labels = label_modes(model.mesh.points, m0, vecs[:, chosen]) if chosen else []
    modes = [
        Mode(
            frequency_hz=float(f[b]),
            damping_ratio=0.0,
            shape=shapes[:, j],
            label=labels[j],
            extra={
                "branch": int(b),
                "branch_started_as": comparison.labels[b],
                "branch_at_first_load": int(b0),
                "mac_to_first_load": mac_b,
                "kind_here": comparison.kinds[col][b],
            },
        )
        for j, (b, b0, mac_b) in enumerate(pairs)
    ]
    return ModeSet(
        modes=tuple(modes),
        coordinates=coords,
        source=f"FE constrained {load} (frame modes, tracked)",
        metadata={
            "state": "constrained",
            "load": load,
            "n_dof": n,
            "mesh": model.mesh.source,
            "attachments": model.attachments(),
            "frame_modes_decided_at": ref_col,
            "not_followed": not_followed,
        },
    )
