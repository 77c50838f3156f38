"""Generalised eigenproblem ``K φ = ω² M φ`` by shift-invert Lanczos (ARPACK).

The shifted matrix ``K - σ M`` (σ < 0, so it is positive definite even for a free
structure) is factorised once with the fastest available direct solver:

* ``"cholmod"``: CHOLMOD supernodal Cholesky via scikit-sparse;
* ``"pardiso"``: MKL PARDISO via pypardiso (symmetric positive definite, upper triangle,
  no iterative refinement, factorised once, solve phase only per Lanczos step);
* ``"scipy"``: SuperLU (``scipy.sparse.linalg.splu``), always available, slowest.

``"auto"`` takes them in that order. BLAS threads: numpy's and scipy's bundled OpenBLAS
are pinned to one thread during the solves (they only do vector work there), and the
factorisation library's BLAS gets the requested number of threads, so the copies do not
oversubscribe the cores (threadpoolctl).

Eigenvectors are mass-normalised (φᵀ M φ = 1); frequencies in Hz, ascending.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from railmodal.errors import NumericalError
from railmodal.progress import ProgressCallback, report

__all__ = ["EigenSolution", "available_factorizations", "blas_threads", "solve_modes"]


@dataclass(frozen=True)
class EigenSolution:
    """Eigenpairs of ``K φ = ω² M φ``.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (n_modes,)
        Natural frequencies ω/2π (Hz), ascending; rigid-body modes excluded.
    vectors : ndarray, shape (n_dof, n_modes)
        Mass-normalised mode shapes on the full DOF set (fixed DOFs are 0).
    rigid_body_frequencies_hz : ndarray
        The rigid-body modes found and skipped (Hz, ≈ 0).
    rigid_body_vectors : ndarray, shape (n_dof, n_rigid)
        Their shapes.
    factorization : str
        Direct solver used.
    timings_s : dict
        Wall time of ``factorize`` and ``eigensolve`` (s).
    """

    frequencies_hz: np.ndarray
    vectors: np.ndarray
    rigid_body_frequencies_hz: np.ndarray
    rigid_body_vectors: np.ndarray
    factorization: str
    timings_s: dict[str, float] = field(default_factory=dict)


#: Environment variable naming factorizations to ignore (comma-separated, e.g.
#: ``cholmod,pardiso``): reproduces a machine without scikit-sparse or pypardiso.
DISABLE_ENV = "RAILMODAL_DISABLE_FACTORIZATIONS"


def available_factorizations() -> list[str]:
    """List the direct solvers importable here, fastest first.

    Those named in the ``RAILMODAL_DISABLE_FACTORIZATIONS`` environment variable are left
    out; ``scipy`` always stays.

    Returns
    -------
    list of str
        Among ``cholmod``, ``pardiso``, ``scipy``, ending with ``scipy``.
    """
    disabled = {s.strip().lower() for s in os.environ.get(DISABLE_ENV, "").split(",")}
    found = []
    if "cholmod" not in disabled:
        try:
            import sksparse.cholmod  # noqa: F401

            found.append("cholmod")
        except ImportError:
            pass
    if "pardiso" not in disabled:
        try:
            import pypardiso  # noqa: F401

            found.append("pardiso")
        except ImportError:
            pass
    found.append("scipy")
    return found


@contextmanager
def blas_threads(factorization_threads: int | None) -> Iterator[None]:
    """Pin numpy/scipy's bundled BLAS to one thread, give the others ``factorization_threads``.

    Libraries loaded from a Python package directory (``site-packages``) are treated as
    numpy/scipy's; the rest (the system OpenBLAS under CHOLMOD, MKL under PARDISO) get
    ``factorization_threads`` (unchanged when None). The thread counts are restored on
    exit.

    Parameters
    ----------
    factorization_threads : int or None
        Threads of the factorization libraries; None leaves them as they are.

    Yields
    ------
    None
        Control, with the thread counts set.
    """
    from threadpoolctl import ThreadpoolController

    controller = ThreadpoolController()
    saved = []
    for lib in controller.lib_controllers:
        bundled = "site-packages" in lib.filepath and "mkl" not in lib.filepath.lower()
        target = 1 if bundled else factorization_threads
        if target is None:
            continue
        saved.append((lib, lib.num_threads))
        lib.set_num_threads(target)
    try:
        yield
    finally:
        for lib, n in saved:
            lib.set_num_threads(n)


def _factorize(a: sp.csc_matrix, method: str) -> Callable[[np.ndarray], np.ndarray]:
    if method == "cholmod":
        from sksparse.cholmod import CholmodNotPositiveDefiniteError, cholesky

        try:
            factor = cholesky(a)
        except CholmodNotPositiveDefiniteError as exc:
            raise NumericalError(f"K - σM is not positive definite: {exc}") from None
        return factor.solve_A
    if method == "pardiso":
        from pypardiso import PyPardisoSolver

        upper = sp.triu(a, format="csr")
        upper.sort_indices()
        solver = PyPardisoSolver(mtype=2)
        solver.set_iparm(1, 1)  # use the values below, not the defaults
        solver.set_iparm(2, 2)  # METIS nested dissection
        solver.set_iparm(8, 0)  # no iterative refinement (3× slower solves otherwise)
        solver.set_iparm(10, 8)
        solver.set_iparm(13, 0)
        solver.set_phase(12)
        solver._check_A(upper)
        solver._call_pardiso(upper, np.zeros((upper.shape[0], 1)))

        def solve(b: np.ndarray) -> np.ndarray:
            solver.set_phase(33)
            return solver._call_pardiso(
                upper, np.asfortranarray(b.reshape(b.shape[0], -1))
            ).reshape(b.shape)

        return solve
    if method == "scipy":
        lu = spla.splu(
            a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        )
        return lu.solve
    raise ValueError(f"unknown factorization {method!r}")


def solve_modes(
    stiffness: sp.spmatrix,
    mass: sp.spmatrix,
    n_modes: int = 20,
    *,
    fixed: np.ndarray | None = None,
    band_hz: tuple[float, float] | None = None,
    n_rigid_expected: int = 0,
    shift_hz: float | None = None,
    factorization: str = "auto",
    threads: int | None = None,
    rigid_tol_hz: float | None = None,
    rigid_rtol: float = 1e4 * float(np.finfo(float).eps),
    tol: float = 1e-10,
    progress: ProgressCallback | None = None,
) -> EigenSolution:
    """Solve the lowest elastic modes (or all modes in a band) of ``(K, M)``.

    Parameters
    ----------
    stiffness, mass : sparse matrices, shape (n_dof, n_dof)
        K (N/m) and M (kg), symmetric.
    n_modes : int
        Number of elastic modes wanted (rigid-body modes come on top).
    fixed : ndarray of int, optional
        DOFs held at zero (eliminated).
    band_hz : (f_lo, f_hi), optional
        Return all modes with f_lo ≤ f ≤ f_hi instead of the lowest ``n_modes``.
    n_rigid_expected : int
        How many rigid-body modes to compute on top (6 for a free structure).
    shift_hz : float, optional
        Shift σ = -(2π shift_hz)²; default 5 % of the band start or 1 Hz-scaled guess.
    factorization : {"auto", "cholmod", "pardiso", "scipy"}
        Direct solver of ``K - σM``.
    threads : int, optional
        BLAS threads of the factorisation library (default: leave as is).
    rigid_tol_hz : float, optional
        Absolute threshold (Hz): modes below it are rigid-body modes. Default: relative.
    rigid_rtol : float
        Relative threshold used when ``rigid_tol_hz`` is None: a mode is a rigid-body mode
        when ω² < ``rigid_rtol`` · λ_max, λ_max = max_i K_ii / M_ii (rad²/s², an estimate
        of the top of the spectrum). A rigid-body mode's computed ω² is round-off, about
        machine epsilon × λ_max whatever the factorization; the default 1e4 · ε leaves a
        factor 100 in frequency above that noise, so the split does not depend on the
        solver, while a suspension mode (ω² ≥ 1e-9 λ_max for any realistic spring) stays
        elastic.
    tol : float
        ARPACK relative accuracy of the eigenvalues.
    progress : ProgressCallback, optional
        Called with ``("eigensolve", step, 3)``.

    Returns
    -------
    EigenSolution
        Elastic frequencies (Hz) and mass-normalised shapes (kg^-1/2), the rigid-body
        modes apart, the factorization used and the timings (s).

    Raises
    ------
    NumericalError
        Non-finite matrices, factorisation failed or ARPACK did not converge.

    Notes
    -----
    The default shift σ = -(2π · 1 Hz)² suits structures whose lowest elastic mode is some
    Hz to some hundred Hz. When the lowest elastic mode found is more than 100× above the
    shift frequency, the factorised ``K - σM`` is dominated by K and its rigid-body part
    swamps the elastic part of every solve (SuperLU then misses modes); the problem is
    solved again with the shift at 5 % of that mode.
    """
    n_full = stiffness.shape[0]
    for name, mat in (("stiffness", stiffness), ("mass", mass)):
        data = sp.csr_matrix(mat).data
        if data.size and not np.isfinite(data).all():
            raise NumericalError(
                f"the {name} matrix has non-finite entries (a material or "
                "boundary value out of physical range?)"
            )
    free = np.ones(n_full, dtype=bool)
    if fixed is not None and len(fixed):
        free[np.asarray(fixed, dtype=np.int64)] = False
    idx = np.nonzero(free)[0]
    k = sp.csr_matrix(stiffness)[idx][:, idx].tocsc()
    m = sp.csr_matrix(mass)[idx][:, idx].tocsc()
    method = available_factorizations()[0] if factorization == "auto" else factorization
    if method not in available_factorizations():
        raise NumericalError(
            f"factorization '{method}' is not available here "
            f"(available: {available_factorizations()})"
        )
    auto_shift = shift_hz is None
    if shift_hz is None:
        shift_hz = max(1.0, 0.5 * band_hz[0]) if band_hz else 1.0
    timings: dict[str, float] = {"factorize": 0.0, "eigensolve": 0.0}
    n_want = n_modes + n_rigid_expected
    with blas_threads(threads):
        freqs, vecs = _eigs(k, m, n_want, shift_hz, band_hz, method, tol, timings, progress)
        if rigid_tol_hz is None:
            kd, md = k.diagonal(), m.diagonal()
            ok = md > 0
            lam_max = float((kd[ok] / md[ok]).max()) if ok.any() else 0.0
            threshold = np.sqrt(max(rigid_rtol * lam_max, 0.0)) / (2 * np.pi)
        else:
            threshold = rigid_tol_hz
        if auto_shift:
            el = freqs[freqs >= threshold]
            if el.size and el[0] > 100 * shift_hz:
                freqs, vecs = _eigs(
                    k, m, n_want, 0.05 * float(el[0]), band_hz, method, tol, timings, progress
                )
    report(progress, "eigensolve", 3, 3)
    # mass-normalise (ARPACK returns M-orthonormal vectors already; enforce), and fix the
    # sign: the largest-magnitude component of every vector is positive
    norms = np.sqrt(np.einsum("ij,ij->j", vecs, m @ vecs))
    vecs = vecs / norms
    peak = vecs[np.argmax(np.abs(vecs), axis=0), np.arange(vecs.shape[1])]
    vecs = vecs * np.where(peak < 0.0, -1.0, 1.0)
    full = np.zeros((n_full, vecs.shape[1]))
    full[idx] = vecs
    rigid = freqs < threshold
    elastic = ~rigid
    f_el, v_el = freqs[elastic], full[:, elastic]
    if band_hz is not None:
        keep = (f_el >= band_hz[0]) & (f_el <= band_hz[1])
        f_el, v_el = f_el[keep], v_el[:, keep]
    else:
        f_el, v_el = f_el[:n_modes], v_el[:, :n_modes]
    return EigenSolution(
        frequencies_hz=f_el,
        vectors=v_el,
        rigid_body_frequencies_hz=freqs[rigid],
        rigid_body_vectors=full[:, rigid],
        factorization=method,
        timings_s=timings,
    )


def _eigs(
    k: sp.csc_matrix,
    m: sp.csc_matrix,
    n_want: int,
    shift_hz: float,
    band_hz: tuple[float, float] | None,
    method: str,
    tol: float,
    timings: dict[str, float],
    progress: ProgressCallback | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Shift-invert Lanczos at σ = -(2π shift_hz)²: ascending frequencies (Hz), vectors."""
    sigma = -((2 * np.pi * shift_hz) ** 2)
    t0 = time.perf_counter()
    a = (k - sigma * m).tocsc()
    a.sort_indices()
    solve = _factorize(a, method)
    timings["factorize"] += time.perf_counter() - t0
    report(progress, "eigensolve", 1, 3)
    op = spla.LinearOperator(a.shape, matvec=solve, dtype=float)
    t0 = time.perf_counter()
    while True:
        n_ask = min(n_want, k.shape[0] - 2)
        ncv = min(k.shape[0] - 1, max(2 * n_ask + 1, n_ask + 20))
        try:
            # a fixed pseudo-random start vector makes the solution reproducible run to
            # run (ARPACK's own is random; a constant vector would miss the modes that are
            # antisymmetric on a symmetric frame)
            v0 = np.random.default_rng(20261221).standard_normal(k.shape[0])
            vals, vecs = spla.eigsh(
                k,
                k=n_ask,
                M=m,
                sigma=sigma,
                which="LM",
                OPinv=op,
                ncv=ncv,
                tol=tol,
                maxiter=max(1000, 30 * n_ask),
                v0=v0,
            )
        except spla.ArpackNoConvergence as exc:
            raise NumericalError(f"ARPACK did not converge: {exc}") from None
        except spla.ArpackError as exc:
            raise NumericalError(
                f"the eigensolver failed ({exc}); are the material values within physical range?"
            ) from None
        order = np.argsort(vals)
        vals, vecs = vals[order], vecs[:, order]
        freqs = np.sqrt(np.maximum(vals, 0.0)) / (2 * np.pi)
        if band_hz is None or freqs[-1] >= band_hz[1] or n_ask >= k.shape[0] - 2:
            break
        n_want = int(n_want * 2)
    timings["eigensolve"] += time.perf_counter() - t0
    return freqs, vecs
