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

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from railmodal.errors import InputError
from railmodal.fem.assembly import Material, SystemMatrices, assemble
from railmodal.fem.boundary import Selection, fixed_dofs, mass_matrix, select_faces, spring_matrix
from railmodal.fem.config import FEConfig, FrameConfig, SelectConfig
from railmodal.fem.describe import Sensor, effective_masses, label_modes, sensor_shapes
from railmodal.fem.mesh import SolidMesh, frame_mesh, read_mesh
from railmodal.fem.solve import solve_modes
from railmodal.modal import Mode, ModeSet
from railmodal.progress import ProgressCallback

__all__ = [
    "FEModeResult",
    "FEModel",
    "StateComparison",
    "build_model",
    "compare_states",
    "solve_state",
]


def _selection(cfg: SelectConfig) -> Selection:
    box = None if cfg.box is None else (tuple(cfg.box[0]), tuple(cfg.box[1]))
    return Selection(surface=cfg.surface, node_set=cfg.node_set, box=box)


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
    masses : list of (name, csr_matrix)
        Mass matrices (kg) of the coupled lumped masses.
    sensors : list of Sensor
        Sensor points for the mode sets.
    config : FEConfig
        The validated configuration.
    """

    mesh: SolidMesh
    system: SystemMatrices
    fixed: np.ndarray
    springs: list[tuple[str, dict[str, sp.csr_matrix]]]
    masses: list[tuple[str, sp.csr_matrix]]
    sensors: list[Sensor]
    config: FEConfig

    @property
    def loads(self) -> list[str]:
        """Load conditions of the springs."""
        return self.config.loads()

    def spring_stiffness(self, load: str | None) -> sp.csr_matrix:
        """Sum of the spring matrices (N/m) at ``load``."""
        n = self.mesh.n_dof
        total = sp.csr_matrix((n, n))
        for name, per_load in self.springs:
            if "*" in per_load:
                total = total + per_load["*"]
            elif load is None:
                raise InputError(f"spring '{name}' depends on the load condition; choose one "
                                 f"of {sorted(per_load)}")
            elif load not in per_load:
                raise InputError(f"spring '{name}' has no stiffness for load condition "
                                 f"'{load}' (has: {sorted(per_load)})")
            else:
                total = total + per_load[load]
        return total

    def lumped_mass(self) -> sp.csr_matrix:
        """Sum of the coupled-mass matrices (kg)."""
        n = self.mesh.n_dof
        total = sp.csr_matrix((n, n))
        for _, mm in self.masses:
            total = total + mm
        return total


#: Bar wave speed sqrt(E/ρ) (m/s) bounds of solids: soft elastomers ≈ 10 m/s, diamond
#: ≈ 18 000 m/s; a factor 5 of margin above.
WAVE_SPEED_RANGE_M_S = (1.0, 1.0e5)


def check_material(youngs_modulus_pa: float, density_kg_m3: float,
                   source: str | None = None) -> None:
    """Refuse a material whose bar wave speed sqrt(E/ρ) (m/s) no solid has.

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
            source=source, field="material")


def mesh_frame_config(frame: FrameConfig, write_to: str | os.PathLike[str] | None = None
                      ) -> SolidMesh:
    """Mesh the built-in frame from its configuration section (checks the element count
    estimate first, see :func:`railmodal.fem.geometry.check_mesh_size`)."""
    from railmodal.fem.geometry import FrameParameters

    params = frame.model_dump()
    order = params.pop("element_order")
    max_elements = params.pop("max_elements")
    return frame_mesh(FrameParameters(**params), order=order, write_to=write_to,
                      max_elements=max_elements)


def build_model(cfg: FEConfig, base_dir: str | os.PathLike[str] = ".",
                source: str | None = None, progress: ProgressCallback | None = None,
                mesh: SolidMesh | None = None) -> FEModel:
    """Mesh (or read), assemble and prepare the boundary conditions of ``cfg``.

    Relative mesh paths are resolved against ``base_dir``; ``source`` (the config file
    name) prefixes error messages. A ready ``mesh`` replaces the config's mesh/frame.
    """
    if mesh is not None:
        pass
    elif cfg.mesh is not None:
        path = Path(cfg.mesh)
        if not path.is_absolute():
            path = Path(base_dir) / path
        mesh = read_mesh(path)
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
    springs = []
    for i, s in enumerate(cfg.springs):
        where = f"springs[{i}].select"
        try:
            faces = select_faces(mesh, _selection(s.select), field=where)
        except InputError as exc:
            raise InputError(exc.detail, source=source, field=where) from None
        table = ({"*": s.stiffness_n_per_m} if s.stiffness_n_per_m is not None
                 else dict(s.stiffness_by_load_n_per_m))
        name = s.name or (s.select.surface or s.select.node_set or f"spring {i + 1}")
        springs.append((name, {k: spring_matrix(mesh, faces, v) for k, v in table.items()}))
    masses = []
    for i, mcfg in enumerate(cfg.masses):
        where = f"masses[{i}].attach"
        try:
            faces = select_faces(mesh, _selection(mcfg.attach), field=where)
        except InputError as exc:
            raise InputError(exc.detail, source=source, field=where) from None
        name = mcfg.name or (mcfg.attach.surface or f"mass {i + 1}")
        masses.append((name, mass_matrix(mesh, faces, mcfg.mass_kg, mcfg.inertia_kg_m2,
                                         mcfg.position_m)))
    sensors = [Sensor(s.name, tuple(s.position_m), tuple(s.directions)) for s in cfg.sensors]
    # assemble last: selections are checked before the expensive part
    system = assemble(mesh, material, backend=cfg.solver.assembly, progress=progress)
    return FEModel(mesh=mesh, system=system, fixed=np.unique(np.concatenate(fixed)),
                   springs=springs, masses=masses, sensors=sensors, config=cfg)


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
        Mass-normalised shapes.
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
    timings_s : dict
        Solver timings (s).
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
        """JSON document: ``modes: [{frequency_hz, label, effective_mass_kg}]``, ``n_dof``,
        ``rigid_body_modes`` (Hz)..."""
        return {
            "state": self.state,
            "load": self.load,
            "n_dof": self.n_dof,
            "rigid_body_modes": [float(f) for f in self.rigid_body_frequencies_hz],
            "suspension_modes_hz": [float(f) for f in self.suspension_frequencies_hz],
            "effective_mass_directions": ["x (kg)", "y (kg)", "z (kg)", "rx (kg m2)",
                                          "ry (kg m2)", "rz (kg m2)"],
            "total_mass_kg": [float(v) for v in self.total_mass],
            "modes": [
                {"frequency_hz": float(f), "label": lab,
                 "effective_mass_kg": [float(v) for v in em]}
                for f, lab, em in zip(self.frequencies_hz, self.labels, self.effective_mass,
                                      strict=True)
            ],
            "sensor_modes": self.modeset.to_dict(),
            "factorization": self.factorization,
            "timings_s": self.timings_s,
            "notes": list(self.notes),
        }


def solve_state(model: FEModel, state: str = "free", load: str | None = None,
                n_modes: int | None = None, springs: bool | None = None,
                masses: bool | None = None, progress: ProgressCallback | None = None
                ) -> FEModeResult:
    """Modes of ``model`` in ``state`` (``"free"`` or ``"constrained"``).

    ``springs`` / ``masses`` override what the state includes (partial states); supports
    are part of the constrained state only. ``load`` picks the springs' load condition
    (default: the first declared).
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
    ks = model.spring_stiffness(load) if use_springs and model.springs else None
    k = k0 + ks if ks is not None else k0
    m = m0 + model.lumped_mass() if use_masses and model.masses else m0
    fixed = model.fixed if use_supports else None
    grounded = (fixed is not None and fixed.size > 0) or ks is not None
    n_extra = 0 if grounded else 6
    notes: list[str] = []
    if state == "constrained" and not grounded:
        notes.append("the constrained state has no supports and no grounded springs: it is "
                     "free (rigid-body modes skipped)"
                     + (", with the coupled masses" if use_masses and model.masses else ""))
    n_susp = 6 if ks is not None else 0
    sol = solve_modes(k, m, n_modes + n_susp, fixed=fixed, band_hz=cfg.band_hz,
                      n_rigid_expected=n_extra, shift_hz=cfg.solver.shift_hz,
                      factorization=cfg.solver.factorization, threads=cfg.solver.threads,
                      progress=progress)
    f, v = sol.frequencies_hz, sol.vectors
    susp = np.zeros(f.size, dtype=bool)
    if ks is not None and f.size:
        es = np.einsum("ij,ij->j", v, ks @ v)
        et = np.einsum("ij,ij->j", v, k @ v)
        susp = es > 0.5 * et
    f_el, v_el = f[~susp], v[:, ~susp]
    if cfg.band_hz is None:
        f_el, v_el = f_el[:n_modes], v_el[:, :n_modes]
        if f_el.size < n_modes:
            notes.append(f"{n_modes} elastic modes asked, {f_el.size} found: the model has "
                         f"{model.mesh.n_dof - (0 if fixed is None else fixed.size)} free DOF"
                         + (f", {int(susp.sum())} modes are suspension modes" if susp.any()
                            else "")
                         + (f", {sol.rigid_body_frequencies_hz.size} rigid-body"
                            if sol.rigid_body_frequencies_hz.size else ""))
    labels = label_modes(model.mesh.points, m0, v_el) if f_el.size else []
    if use_masses and model.masses and f_el.size:
        # a mode whose kinetic energy sits mostly in one lumped mass is that mass on its mount
        shares = np.array([np.einsum("ij,ij->j", v_el, mm @ v_el) for _, mm in model.masses])
        for j in range(f_el.size):
            i = int(np.argmax(shares[:, j]))
            if shares[i, j] > 0.5:
                labels[j] = (f"{model.masses[i][0]} on its mount "
                             f"({100 * shares[i, j]:.0f} % of kinetic energy)")
            elif shares[:, j].sum() > 0.5:
                top = np.argsort(shares[:, j])[::-1][:2]
                parts = ", ".join(f"{model.masses[t][0]} {100 * shares[t, j]:.0f} %" for t in top)
                labels[j] = f"masses on their mounts ({parts} of kinetic energy)"
    eff, totals = effective_masses(model.mesh.points, m, v_el)
    coords, shapes = sensor_shapes(model.mesh, model.sensors, v_el)
    name = state if springs is None and masses is None else (
        "springs only" if use_springs and not use_masses else
        "masses only" if use_masses and not use_springs else state)
    modes = [
        Mode(frequency_hz=float(fj), damping_ratio=0.0, shape=shapes[:, j], label=labels[j],
             extra={"effective_mass_kg": [float(x) for x in eff[j]]})
        for j, fj in enumerate(f_el)
    ]
    modeset = ModeSet(modes=tuple(modes), coordinates=coords, source="fem",
                      metadata={"state": name, "load": load, "n_dof": model.mesh.n_dof,
                                "mesh": model.mesh.source})
    return FEModeResult(state=name, load=load, frequencies_hz=f_el, vectors=v_el,
                        labels=labels, effective_mass=eff, total_mass=totals,
                        rigid_body_frequencies_hz=sol.rigid_body_frequencies_hz,
                        suspension_frequencies_hz=f[susp], n_dof=model.mesh.n_dof,
                        modeset=modeset, factorization=sol.factorization,
                        timings_s=sol.timings_s, notes=tuple(notes))


@dataclass(frozen=True)
class StateComparison:
    """Elastic modes of the free structure tracked through the boundary conditions.

    Attributes
    ----------
    labels : list of str
        Labels of the free modes.
    frequencies_hz : dict of str to ndarray
        Column name (``free``, ``springs AW0``, ``masses``, ``constrained AW0``...) →
        frequency (Hz) of the mode matched to each free mode (NaN if no match).
    mac : dict of str to ndarray
        Mass-weighted MAC of each match.
    loads : list of str
        Load conditions compared.
    results : dict of str to FEModeResult
        The solved states behind the columns (``free``, ``masses``, ``springs AW0``,
        ``constrained AW0``...), with their own mode order and sensor mode sets.
    """

    labels: list[str]
    frequencies_hz: dict[str, np.ndarray]
    mac: dict[str, np.ndarray]
    loads: list[str]
    results: dict[str, FEModeResult] = field(default_factory=dict)

    def contributions(self, load: str) -> dict[str, np.ndarray]:
        """Shift (Hz) from free to constrained at ``load`` split into springs alone, masses
        alone and their interaction (the remainder)."""
        f0 = self.frequencies_hz["free"]
        ds = self.frequencies_hz[f"springs {load}"] - f0
        dm = self.frequencies_hz["masses"] - f0
        total = self.frequencies_hz[f"constrained {load}"] - f0
        return {"springs": ds, "masses": dm, "interaction": total - ds - dm, "total": total}


def matched_modes(ref: FEModeResult, other: FEModeResult, mass: sp.spmatrix,
                  min_mac: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """For each mode of ``ref``, the mode of ``other`` with the best mass-weighted MAC
    (``φ_aᵀ M φ_b`` over the bare structure's mass ``mass``, kg).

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


def _match(ref: FEModeResult, other: FEModeResult, m0: sp.spmatrix):
    index, score = matched_modes(ref, other, m0)
    freq = np.where(index >= 0, other.frequencies_hz[np.maximum(index, 0)], np.nan)
    return freq.astype(float), score


def compare_states(model: FEModel, n_modes: int | None = None,
                   loads: list[str] | None = None,
                   progress: ProgressCallback | None = None) -> StateComparison:
    """Free vs constrained per load, with springs-only and masses-only partial states.

    Solves: free, masses only, and per load springs only and constrained. Each free elastic
    mode is matched (mass-weighted MAC ≥ 0.5 on the structure) to a mode of every state.
    """
    loads = loads if loads is not None else (model.loads or [None])
    n_modes = n_modes or model.config.n_modes
    m0 = model.system.mass
    free = solve_state(model, "free", n_modes=n_modes, progress=progress)
    # coupled masses add local modes (a mass rocking on its mount) below the frame modes
    extra = n_modes + 3 * len(model.masses) + 4
    freqs = {"free": free.frequencies_hz.copy()}
    macs = {"free": np.ones(free.frequencies_hz.size)}
    results = {"free": free}
    masses = solve_state(model, "free", n_modes=extra, masses=True, progress=progress)
    results["masses"] = masses
    freqs["masses"], macs["masses"] = _match(free, masses, m0)
    for load in loads:
        tag = load or "-"
        sp_only = solve_state(model, "free", load=load, n_modes=extra, springs=True,
                              progress=progress)
        freqs[f"springs {tag}"], macs[f"springs {tag}"] = _match(free, sp_only, m0)
        con = solve_state(model, "constrained", load=load, n_modes=extra, progress=progress)
        freqs[f"constrained {tag}"], macs[f"constrained {tag}"] = _match(free, con, m0)
        results[f"springs {tag}"] = sp_only
        results[f"constrained {tag}"] = con
    return StateComparison(labels=free.labels, frequencies_hz=freqs, mac=macs,
                           loads=[load or "-" for load in loads], results=results)
