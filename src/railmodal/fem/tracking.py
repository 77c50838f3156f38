"""Continuous mode tracking along a homotopy of boundary conditions.

A state comparison (free frame → on its springs → with its equipment masses → loaded)
is a path of linear stages: in stage ``i`` the matrices are ``K(s) = K_i + s ΔK_i``,
``M(s) = M_i + s ΔM_i`` for s from 0 to 1, the end of one stage being the start of the
next. Each stage is walked in small steps; at every step the lowest modes are solved and
each *branch* (a continuous curve λ(s)) is continued by the assignment that maximises the
sum of the mass-weighted MACs between consecutive steps (Hungarian algorithm); a step
whose assignment is poor (MAC < ``min_mac``) is bisected. Modes not continuing any branch
start new branches (modes entering the window from above, such as an equipment mass
rocking on its bracket as the mass is switched on).

What this gives, and what it checks:

* A frequency shift attributed stage by stage without jumps: a branch is one eigenvalue
  curve, so its shift is its own.
* **Veering**: two branches whose shapes rotate into each other while their frequencies
  are close (the angles asin √MAC of each branch's previous shape with the *other*
  branch's new shape, summed over the steps, give an exchange sin² ≥ ``veer_mac``; the
  sum does not depend on the step size; relative gap between 1e-6 and ``veer_gap``: a
  repeated eigenvalue is not a veering) are reported as a veering pair, at the step
  where their gap is smallest; the branch keeps its eigenvalue, its shape changes.
* **Rayleigh monotonicity** by index: in a stage that only adds stiffness (ΔK ⪰ 0,
  ΔM = 0) no sorted eigenvalue may fall; in one that only adds mass none may rise. The
  sorted spectra of every step are kept and checked (a violation means the solver missed
  or invented a mode).
* **Path consistency**: the Hellmann–Feynman rate ``dλ/ds = φᵀ (ΔK - λ ΔM) φ``
  (φᵀ M(s) φ = 1) integrated along a branch (trapezoid rule) must equal the branch's
  eigenvalue change; a jump to another curve breaks that (reported per branch and stage).

Frequencies in Hz, eigenvalues λ = ω² in rad²/s²; MAC weighted by ``mac_mass`` (the bare
structure's mass, kg) on the DOFs it spans.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.linalg import eigh
from scipy.optimize import linear_sum_assignment

from railmodal.fem.solve import solve_modes
from railmodal.progress import ProgressCallback, report

__all__ = ["Stage", "TrackedPath", "Veering", "track_modes"]


@dataclass(frozen=True)
class Stage:
    """One linear stage of the path.

    Attributes
    ----------
    name : str
        Label (``springs AW0``, ``masses``, ``AW0→AW3``...).
    delta_stiffness : sparse matrix or None
        ΔK (N/m) added over the stage.
    delta_mass : sparse matrix or None
        ΔM (kg) added over the stage.
    steps : int
        Uniform steps (before bisection).
    """

    name: str
    delta_stiffness: sp.spmatrix | None = None
    delta_mass: sp.spmatrix | None = None
    steps: int = 6


@dataclass(frozen=True)
class Veering:
    """Two branches exchanging their shapes.

    Attributes
    ----------
    branches : (int, int)
        Branch indices.
    stage : str
        Stage where it happens.
    s : float
        Stage parameter of the smallest frequency gap (0–1).
    frequencies_hz : (float, float)
        The two branches' frequencies there (Hz).
    exchange_mac : float
        sin² of the summed shape rotation between the two (0–1; 1 = full exchange).
    """

    branches: tuple[int, int]
    stage: str
    s: float
    frequencies_hz: tuple[float, float]
    exchange_mac: float


@dataclass
class TrackedPath:
    """Branches followed along the path.

    Attributes
    ----------
    stage_names : list of str
        The stages in order.
    t : ndarray, shape (n_steps,)
        Path parameter: stage index + s (0 = start, len(stages) = end).
    frequencies_hz : ndarray, shape (n_steps, n_branches)
        Frequency of each branch at each step (NaN where the branch is not in the window).
    consecutive_mac : ndarray, shape (n_steps, n_branches)
        MAC of each branch with its previous step (1 at its first step, NaN outside).
    born : ndarray of int
        Step at which each branch entered the window (0 = present at the start).
    spectra_hz : list of ndarray
        Sorted spectrum (Hz) at each step, rigid-body and suspension modes included.
    stage_of_step : ndarray of int
        Stage index of each step (-1 for the start).
    veerings : list of Veering
        The veerings found along the path.
    hf_error_hz : ndarray, shape (n_stages, n_branches)
        |Hellmann–Feynman integral − actual change| per stage, in Hz.
    end_vectors : ndarray, shape (n_dof, n_branches)
        Shapes at the end (zero for branches that left the window).
    start_vectors : ndarray, shape (n_dof, n_branches)
        Shapes of the tracked modes at the start (columns past ``n_track`` are zero).
    monotonicity : dict of str to float
        Largest violation of Rayleigh monotonicity per stiffness-only / mass-only stage,
        relative to the eigenvalue (0 = none).
    stage_vectors : list of ndarray
        Branch shapes (n_dof, n_branches at that point) at the end of each stage.
    """

    stage_names: list[str]
    t: np.ndarray
    frequencies_hz: np.ndarray
    consecutive_mac: np.ndarray
    born: np.ndarray
    spectra_hz: list[np.ndarray]
    stage_of_step: np.ndarray
    veerings: list[Veering] = field(default_factory=list)
    hf_error_hz: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    end_vectors: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    start_vectors: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    monotonicity: dict[str, float] = field(default_factory=dict)
    stage_vectors: list[np.ndarray] = field(default_factory=list)

    def at_stage_end(self, stage: int) -> np.ndarray:
        """Return the branch frequencies at the end of one stage.

        Parameters
        ----------
        stage : int
            Stage index (0-based); -1: the start of the path.

        Returns
        -------
        ndarray, shape (n_branches,)
            Frequency (Hz) of each branch (NaN: not in the window).
        """
        if stage < 0:
            return self.frequencies_hz[0]
        idx = np.nonzero(self.stage_of_step == stage)[0]
        return self.frequencies_hz[idx[-1]]

    def veering_partners(self, branch: int) -> list[Veering]:
        """Return the veerings a branch takes part in.

        Parameters
        ----------
        branch : int
            Branch index (0-based).

        Returns
        -------
        list of Veering
            The veerings, in the order of :attr:`veerings`.
        """
        return [v for v in self.veerings if branch in v.branches]


def _mac(a: np.ndarray, b: np.ndarray, mass: sp.spmatrix, n: int) -> np.ndarray:
    a, b = a[:n], b[:n]
    mb = mass @ b
    cross = a.T @ mb
    na = np.einsum("ij,ij->j", a, mass @ a)
    nb = np.einsum("ij,ij->j", b, mb)
    return cross**2 / np.maximum(np.outer(na, nb), 1e-300)


def _dense_modes(k: np.ndarray, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All modes of dense ``(K, M)`` whose M may be singular on some coordinates.

    A coordinate without mass and stiffness (an equipment body not yet attached) is left
    out (zero in every vector); one with stiffness but no mass (a massless body on its
    links) is condensed statically, exactly — its eigenvalues are infinite:
    ``K_c = K_aa - K_ab K_bb⁻¹ K_ba``, ``x_b = -K_bb⁻¹ K_ba x_a``.
    """
    mrow = np.abs(m).sum(axis=1)
    krow = np.abs(k).sum(axis=1)
    has_m = mrow > 1e-14 * max(float(mrow.max(initial=0.0)), 1e-300)
    has_k = krow > 1e-14 * max(float(krow.max(initial=0.0)), 1e-300)
    if has_m.all():
        return eigh(k, m)
    a, b = np.nonzero(has_m)[0], np.nonzero(~has_m & has_k)[0]
    vec = np.zeros((k.shape[0], a.size))
    if b.size:
        x = np.linalg.solve(k[np.ix_(b, b)], k[np.ix_(b, a)])
        kc = k[np.ix_(a, a)] - k[np.ix_(a, b)] @ x
        lam, va = eigh(0.5 * (kc + kc.T), m[np.ix_(a, a)])
        vec[b] = -x @ va
    else:
        lam, va = eigh(k[np.ix_(a, a)], m[np.ix_(a, a)])
    vec[a] = va
    return lam, vec


def track_modes(
    stiffness: sp.spmatrix,
    mass: sp.spmatrix,
    stages: Sequence[Stage],
    n_track: int,
    *,
    n_window: int | None = None,
    fixed: np.ndarray | None = None,
    mac_mass: sp.spmatrix | None = None,
    min_mac: float = 0.7,
    max_bisections: int = 3,
    veer_mac: float = 0.1,
    veer_gap: float = 0.1,
    min_frequency_hz: float = 0.0,
    rigid_rtol: float = 1e-10,
    factorization: str = "auto",
    progress: ProgressCallback | None = None,
) -> TrackedPath:
    """Follow the lowest ``n_track`` modes of ``(stiffness, mass)`` along ``stages``.

    Parameters
    ----------
    stiffness, mass : sparse matrices or dense ndarrays
        K (N/m) and M (kg) at the start of the path. Dense (reduced) matrices are solved
        completely with ``scipy.linalg.eigh`` at each step (``fixed`` then unused;
        coordinates without mass are condensed statically, see :func:`_dense_modes`); sparse
        ones with :func:`railmodal.fem.solve.solve_modes`.
    stages : sequence of Stage
        The linear stages, in order.
    n_track : int
        Branches tracked from the start (the lowest elastic modes above
        ``min_frequency_hz``).
    n_window : int, optional
        Modes solved per step (default ``n_track + 12``); branches entering this window
        from above are added.
    fixed : ndarray of int, optional
        DOFs held at zero throughout.
    mac_mass : sparse matrix, optional
        Mass (kg) weighting the MAC; default ``mass``. May span only the first DOFs.
    min_mac : float
        Consecutive-step MAC below which a step is bisected.
    max_bisections : int
        Bisection depth per step.
    veer_mac, veer_gap : float
        Veering thresholds (cross-MAC, relative frequency gap).
    min_frequency_hz : float
        Modes below this (Hz) are not tracked as branches (suspension modes); they stay in
        the spectra for the monotonicity check.
    rigid_rtol : float
        Dense case: eigenvalues below ``rigid_rtol`` × the largest are rigid-body modes.
    factorization : str
        Direct solver (see :func:`railmodal.fem.solve.solve_modes`).
    progress : ProgressCallback, optional
        Called with ``("tracking", step, n_steps)``.

    Returns
    -------
    TrackedPath
        The branches' frequencies (Hz), MACs, veerings and shapes along the path.
    """
    n_window = n_window or n_track + 12
    mac_mass = mass if mac_mass is None else mac_mass
    n_mac = mac_mass.shape[0]
    dense = isinstance(stiffness, np.ndarray)
    if dense:
        k_cur, m_cur = np.asarray(stiffness, dtype=float), np.asarray(mass, dtype=float)
    else:
        k_cur, m_cur = sp.csr_matrix(stiffness), sp.csr_matrix(mass)

    def solve(k, m):
        if dense:
            lam, vec = _dense_modes(0.5 * (k + k.T), 0.5 * (m + m.T))
            scale = max(float(np.abs(lam).max(initial=0.0)), 1e-300)
            rigid = lam < rigid_rtol * scale
            f_all = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
            spectrum = f_all[: n_window + int(rigid.sum())]
            f_el, v_el = f_all[~rigid][:n_window], vec[:, ~rigid][:, :n_window]
        else:
            sol = solve_modes(
                k, m, n_window, fixed=fixed, n_rigid_expected=6, factorization=factorization
            )
            spectrum = np.sort(np.concatenate([sol.rigid_body_frequencies_hz, sol.frequencies_hz]))
            f_el, v_el = sol.frequencies_hz, sol.vectors
        keep = f_el >= min_frequency_hz
        return f_el[keep], v_el[:, keep], spectrum

    f0, v0, spec0 = solve(k_cur, m_cur)
    n_track = min(n_track, f0.size)
    branch_vec = [v0[:, j] for j in range(n_track)]
    branch_f = [[float(f0[j])] for j in range(n_track)]
    branch_mac = [[1.0] for _ in range(n_track)]
    branch_born = [0] * n_track
    alive = list(range(n_track))
    ts, spectra, stage_of_step = [0.0], [spec0], [-1]
    hf_rate: list[list[float]] = [[np.nan] for _ in range(n_track)]  # dλ/ds per step
    veer_candidates: dict[tuple[int, int], list] = {}
    monotonicity: dict[str, float] = {}
    hf_err: dict[int, dict[int, float]] = {}
    stage_snaps: list[np.ndarray] = []
    total = sum(st.steps for st in stages)

    def rates(vec: np.ndarray, lam: float, dk, dm) -> float:
        r = 0.0
        if dk is not None:
            r += float(vec @ (dk @ vec))
        if dm is not None:
            r -= lam * float(vec @ (dm @ vec))
        return r

    for si, st in enumerate(stages):
        conv = np.asarray if dense else sp.csr_matrix
        dk = None if st.delta_stiffness is None else conv(st.delta_stiffness)
        dm = None if st.delta_mass is None else conv(st.delta_mass)
        k_start, m_start = k_cur, m_cur
        # rates at the stage start for the alive branches (same matrices, new direction)
        start_rate = {}
        for b in alive:
            lam = (2 * np.pi * branch_f[b][-1]) ** 2
            start_rate[b] = rates(branch_vec[b], lam, dk, dm)
        stage_lam0 = {b: (2 * np.pi * branch_f[b][-1]) ** 2 for b in alive}
        stage_int = {b: 0.0 for b in alive}
        prev_rate = dict(start_rate)
        s_prev = 0.0
        kind = (
            "stiffness"
            if dm is None and dk is not None
            else "mass"
            if dk is None and dm is not None
            else None
        )
        grid = list(np.linspace(0.0, 1.0, st.steps + 1)[1:])
        depth = {s: 0 for s in grid}
        while grid:
            s = grid[0]
            k = k_start + s * dk if dk is not None else k_start
            m = m_start + s * dm if dm is not None else m_start
            f, v, spectrum = solve(k, m)
            mac = (
                _mac(np.column_stack([branch_vec[b] for b in alive]), v, mac_mass, n_mac)
                if alive
                else np.zeros((0, f.size))
            )
            rows, cols = linear_sum_assignment(-mac) if alive else ([], [])
            assigned = dict(zip(rows, cols, strict=True))
            # the top of the window is where modes enter and leave: judge the rest
            judged = [mac[r, c] for r, c in assigned.items() if c < max(f.size - 4, 1)]
            worst = min(judged, default=1.0)
            if worst < min_mac and depth[s] < max_bisections:
                mid = 0.5 * (s_prev + s)
                depth[mid] = depth[s] + 1
                depth[s] += 1
                grid.insert(0, mid)
                continue
            grid.pop(0)
            # cross-MAC for veering: previous shape of a vs the new shape of b
            for r, c in assigned.items():
                for r2, c2 in assigned.items():
                    if r2 <= r:
                        continue
                    cross = max(mac[r, c2], mac[r2, c])
                    fa, fb = f[c], f[c2]
                    gap = abs(fa - fb) / max(min(fa, fb), 1e-12)
                    # a repeated eigenvalue (symmetry) mixes shapes at zero gap: no veering
                    if cross > 1e-6 and 1e-6 < gap < veer_gap:
                        key = (alive[r], alive[r2])
                        veer_candidates.setdefault(key, []).append(
                            (gap, st.name, s, (float(fa), float(fb)), float(cross))
                        )
            new_alive = []
            for r, c in assigned.items():
                b = alive[r]
                lam = (2 * np.pi * f[c]) ** 2
                rate = rates(v[:, c], lam, dk, dm)
                stage_int[b] += 0.5 * (prev_rate[b] + rate) * (s - s_prev)
                prev_rate[b] = rate
                branch_vec[b] = v[:, c]
                branch_f[b].append(float(f[c]))
                branch_mac[b].append(float(mac[r, c]))
                hf_rate[b].append(rate)
                new_alive.append(b)
            dead = set(alive) - set(new_alive)
            for b in dead:
                branch_f[b].append(np.nan)
                branch_mac[b].append(np.nan)
                hf_rate[b].append(np.nan)
            # modes continuing no branch: new branches (entering from above)
            taken = set(assigned.values())
            for c in range(f.size):
                if c in taken:
                    continue
                b = len(branch_vec)
                branch_vec.append(v[:, c])
                branch_f.append([np.nan] * len(ts) + [float(f[c])])
                branch_mac.append([np.nan] * len(ts) + [1.0])
                hf_rate.append([np.nan] * len(ts) + [np.nan])
                branch_born.append(len(ts))
                new_alive.append(b)
                lam_b = (2 * np.pi * f[c]) ** 2
                prev_rate[b] = rates(v[:, c], lam_b, dk, dm)
                stage_lam0[b] = lam_b
                stage_int[b] = 0.0
            alive = sorted(new_alive, key=lambda b: branch_f[b][-1])
            if kind is not None:
                prev_spec = spectra[-1]
                n = min(prev_spec.size, spectrum.size)
                a, bb = prev_spec[:n] ** 2, spectrum[:n] ** 2
                scale = np.maximum(a, 1e-12 * max(a.max(), 1.0))
                viol = (a - bb) / scale if kind == "stiffness" else (bb - a) / scale
                # the top of the window can differ between steps (a mode entering it)
                viol = viol[: max(n - 1, 0)]
                monotonicity[st.name] = max(
                    monotonicity.get(st.name, 0.0), float(viol.max(initial=0.0))
                )
            ts.append(si + s)
            spectra.append(spectrum)
            stage_of_step.append(si)
            s_prev = s
            report(progress, "tracking", min(len(ts) - 1, total), total)
        k_cur = k_start + dk if dk is not None else k_start
        m_cur = m_start + dm if dm is not None else m_start
        for b in list(stage_int):
            if b in alive and np.isfinite(branch_f[b][-1]):
                lam1 = (2 * np.pi * branch_f[b][-1]) ** 2
                err_lam = abs(stage_int[b] - (lam1 - stage_lam0[b]))
                # convert to Hz at the branch's frequency
                stage_int[b] = err_lam / (2 * (2 * np.pi) ** 2 * max(branch_f[b][-1], 1e-9))
            else:
                stage_int[b] = np.nan
        hf_err[si] = dict(stage_int)
        snap = np.zeros((branch_vec[0].size, len(branch_vec)))
        for b in alive:
            snap[:, b] = branch_vec[b]
        stage_snaps.append(snap)
    n_b = len(branch_vec)
    n_steps = len(ts)
    freqs = np.full((n_steps, n_b), np.nan)
    macs = np.full((n_steps, n_b), np.nan)
    for b in range(n_b):
        row = branch_f[b] + [np.nan] * (n_steps - len(branch_f[b]))
        freqs[:, b] = row[:n_steps]
        mrow = branch_mac[b] + [np.nan] * (n_steps - len(branch_mac[b]))
        macs[:, b] = mrow[:n_steps]
    hf = np.full((len(stages), n_b), np.nan)
    for si, errors in hf_err.items():
        for b, err in errors.items():
            hf[si, b] = err
    veerings = []
    for (a, b), hits in veer_candidates.items():
        # the shapes' rotation into each other, summed over the steps (step-size
        # independent, unlike one step's cross-MAC)
        angle = float(sum(np.arcsin(np.sqrt(min(h[4], 1.0))) for h in hits))
        exchange = float(np.sin(min(angle, np.pi / 2)) ** 2)
        if exchange < veer_mac:
            continue
        gap, name, s, fr, _ = min(hits)
        veerings.append(Veering((a, b), name, float(s), fr, exchange))
    veerings.sort(key=lambda v: (v.stage, v.s))
    end = np.zeros((branch_vec[0].size if branch_vec else 0, n_b))
    for b in alive:
        end[:, b] = branch_vec[b]
    start = np.zeros_like(end)
    start[:, :n_track] = v0[:, :n_track]
    return TrackedPath(
        stage_names=[st.name for st in stages],
        t=np.array(ts),
        frequencies_hz=freqs,
        consecutive_mac=macs,
        born=np.array(branch_born),
        spectra_hz=spectra,
        stage_of_step=np.array(stage_of_step),
        veerings=veerings,
        hf_error_hz=hf,
        end_vectors=end,
        start_vectors=start,
        monotonicity=monotonicity,
        stage_vectors=[np.pad(v, ((0, 0), (0, n_b - v.shape[1]))) for v in stage_snaps],
    )
