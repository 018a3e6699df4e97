"""Eigenvalue analyses about a (pre-stressed) state: natural frequencies and mode shapes, linear buckling."""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack

from .critical import LOAD_SHARE_LIMIT
from ..errors import SolverError
from ..fe.assembly import jacobi_scale
from ..fe.quadrature import gauss_legendre
from .static import StaticResult
from ..validate import count as _count

#: kinetic-energy channels used to name a mode, in the order of ``Modes.shares``
CHANNELS = ("axial", "bending-y", "bending-z", "torsion", "section")


@dataclass(frozen=True)
class ModalSettings:
    """Policy of the eigenvalue analyses (``solve_modes``, ``solve_buckling``: ``settings=``).

    ``dense_limit``: up to this many free coordinates the dense solver runs by default (measured: shift-invert
    eigsh is faster from about 100 free coordinates); ``dense_max``: dense solves beyond this size would need
    gigabytes, so a failing sparse solve raises instead of falling back; ``rigid_share``: a mode whose M-norm lies
    to this fraction in the rigid-body motions of its state is "rigid"."""

    dense_limit: int = 150
    dense_max: int = 8000
    rigid_share: float = 1.0 - 1e-4


_DEFAULTS = ModalSettings()


def _settings(settings) -> ModalSettings:
    """The analysis policy: the defaults for None, else a ModalSettings (checked before any work)."""
    if settings is None:
        return _DEFAULTS
    if not isinstance(settings, ModalSettings):
        raise TypeError(f"settings must be a ModalSettings or None, got {type(settings).__name__}")
    return settings


# ---- shared helpers -------------------------------------------------------------------------
def _resolve_state(model, state, load_factor) -> tuple[np.ndarray, float]:
    """The state q to linearize about and the load factor its loads carry: the reference state
    (unloaded, factor 0), a StaticResult (its final state is at factor 1) or an array (factor 1,
    the caller asserts it is in equilibrium with the model's loads) unless ``load_factor`` says otherwise."""
    if state is None:
        q, lam = model.reference_state(), 0.0
    elif isinstance(state, StaticResult):
        if state.model is not model:
            raise ValueError(f"state is a StaticResult of another model ({state.model!r}), not of {model!r}")
        q, lam = np.asarray(state.state, dtype=float), 1.0
    else:
        q, lam = np.asarray(state, dtype=float), 1.0
        if q.shape != (model.n,):
            raise ValueError(f"state must be None, a StaticResult or an array of shape ({model.n},), got shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError("state must hold finite coordinates, got NaN or inf")
    if load_factor is not None:
        lam = float(load_factor)
        if not math.isfinite(lam):
            raise ValueError(f"load_factor must be finite, got {load_factor!r}")
    return q.copy(), lam


def _load_jacobian(model, q: np.ndarray) -> sp.csr_matrix | None:
    """dQ_ext/dq at q, or None when no load depends on the state (dead forces only)."""
    data = model.external_data(q)[1]
    return None if data is None else model.pattern().csr(data)


def _tangent(model, q: np.ndarray, lam: float) -> sp.csr_matrix:
    """K_t = d2U/dq2 - lam dQ_ext/dq in full coordinates."""
    K = model.tangent_stiffness(q)
    J = _load_jacobian(model, q)
    return K if J is None or lam == 0.0 else (K - lam * J).tocsr()


def _symmetric(A: sp.spmatrix, name: str) -> sp.csc_matrix:
    """The symmetric part of A; a dead moment in global axes is not conservative in 3D, so its load
    Jacobian has a skew part, which the symmetric eigensolvers cannot take and which we report."""
    A = sp.csr_matrix(A)
    skew = abs(A - A.T).max() if A.nnz else 0.0
    scale = abs(A).max() if A.nnz else 0.0
    if skew > 1e-8 * scale:
        warnings.warn(f"{name} is not symmetric (max skew part {skew:.3e} of max entry {scale:.3e}, from the "
                      "load Jacobian of moments); its symmetric part is used", RuntimeWarning, stacklevel=3)
    return (0.5 * (A + A.T)).tocsc()


def model_size(model) -> float:
    """Diagonal of the bounding box of all reference nodes (the length for a straight beam)."""
    pts = np.concatenate([b.reference[:, 0:3] for b in model.beams])
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) or max(b.length for b in model.beams)


def amplitude(model, shapes: np.ndarray) -> np.ndarray:
    """Largest displacement of a material point of each column of ``shapes`` (n, k), bounded from
    above by |dr| + c (|dr_y| + |dr_z|) at the nodes, c the section's outer radius: torsion and
    section modes move the section without moving the centre line."""
    amp = np.zeros(shapes.shape[1])
    for b in model.beams:
        c = float(np.max(np.linalg.norm(b.section.outline(16), axis=1)))
        fam = b.family
        X = model.beam_state(shapes, b).reshape(b.nodes, fam.nvec, 3, -1)
        norms = np.linalg.norm(X, axis=2)                     # (nodes, vectors, k)
        if not fam.has_section:                               # the cable: its section turns with r_x
            amp = np.maximum(amp, np.max(norms[:, 0] + c * norms[:, fam.index("r_x")], axis=0))
            continue
        iy, iz = fam.index("r_y"), fam.index("r_z")
        amp = np.maximum(amp, np.max(norms[:, 0] + c * (norms[:, iy] + norms[:, iz]), axis=0))
    return amp


def _reduced(model, q: np.ndarray, lam: float, mass: sp.spmatrix | None = None, tangent: sp.spmatrix | None = None):
    """Condensation and the reduced symmetric matrices T^T K_t T (and T^T M T); ``tangent``: K_t at (q, lam)
    where the caller has it already."""
    cond = model.condensation()
    if cond.free.size == 0:
        raise ValueError("the model has no free coordinates (everything is fixed): nothing to solve")
    T = cond.T.tocsc()
    red = model.reduction()                      # the model's condensation map (ancf_fem.fe.assembly), built once
    K = _symmetric(red.reduce(_tangent(model, q, lam) if tangent is None else tangent), "the tangent stiffness")
    M = None if mass is None else red.reduce(mass).tocsc()
    return cond, T, K, M


def _reduced_dense(model, q: np.ndarray, lam: float, mass: sp.spmatrix | np.ndarray):
    """(condensation, T^T K_t T, T^T M T): the reduced symmetric matrices as dense arrays for the dense eigensolver,
    straight from the pattern data through the model's Reduction (no sparse matrix is built and converted: at the
    sizes the dense solver takes, those conversions cost more than the eigensolver, benchmarks/RESULTS.md).
    ``mass``: the full mass matrix, or its data in the model's pattern (``Model.mass_data``)."""
    cond = model.condensation()
    if cond.free.size == 0:
        raise ValueError("the model has no free coordinates (everything is fixed): nothing to solve")
    red = model.reduction()
    data = model.internal_data(q, 2)[2]
    J = model.external_data(q)[1] if lam != 0.0 else None
    if J is not None:
        data = data - lam * J
    nz = cond.free.size

    def dense(d: np.ndarray) -> np.ndarray:
        A = np.zeros((nz, nz))
        A[red.rows, red.cols] = d
        return A

    K = dense(red.data(data))
    skew = float(np.abs(K - K.T).max()) if K.size else 0.0
    scale = float(np.abs(K).max()) if K.size else 0.0
    if skew > 1e-8 * scale:
        warnings.warn(f"the tangent stiffness is not symmetric (max skew part {skew:.3e} of max entry {scale:.3e}, "
                      "from the load Jacobian of moments); its symmetric part is used", RuntimeWarning, stacklevel=3)
    K = 0.5 * (K + K.T)
    md = mass if isinstance(mass, np.ndarray) and mass.ndim == 1 else model.pattern().data_of(mass)
    M = dense(red.data(md)) if md is not None else red.matrix(mass).toarray()
    return cond, K, M


# ---- natural frequencies --------------------------------------------------------------------
@dataclass
class Modes:
    """Natural frequencies and mass-normalized mode shapes (phi^T M phi = 1) about ``state``.

    ``eigenvalues`` are omega^2 with their sign (round-off makes rigid modes slightly negative; a
    genuinely negative one means the state is unstable); ``omega`` clips them at 0. ``shapes`` is
    (n, k) in full model coordinates. ``kind`` names each mode by the channel holding most of its
    kinetic energy, ``shares`` (k, 5) the fractions per channel of ``CHANNELS`` and ``rigid_share``
    the fraction of its M-norm in the rigid-body motions of the state.

    The names are computed on first read of ``kind``, ``shares`` or ``rigid_share`` (or ``select``, ``table``),
    once, from ``mass`` (the full mass matrix the shapes are normalized with: the model's, with ``rotary`` inertia
    as the analysis took it) and ``settings.rigid_share``: an analysis asked for
    frequencies does not pay for them (the house rule: an effect that is off costs nothing), and the values are
    those an eager naming gives."""

    model: object
    state: np.ndarray
    eigenvalues: np.ndarray
    shapes: np.ndarray
    method: str
    rotary: bool = False
    settings: ModalSettings = _DEFAULTS
    omega: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.omega = np.sqrt(np.clip(self.eigenvalues, 0.0, None))

    @property
    def mass(self) -> sp.csr_matrix:
        """The full mass matrix M of phi^T M phi = 1 (the model's, assembled once)."""
        return self.model.mass_matrix(rotary=self.rotary)

    @cached_property
    def _naming(self) -> tuple[list[str], np.ndarray, np.ndarray]:
        """(kind, shares, rigid_share), computed once (``_classify``)."""
        shares, rigid = _classify(self.model, self.state, self.shapes, self.mass)
        kind = np.where(rigid >= self.settings.rigid_share, "rigid",
                        np.asarray(CHANNELS)[np.argmax(shares, axis=1)]).tolist()
        return kind, shares, rigid

    @property
    def kind(self) -> list[str]:
        return self._naming[0]

    @property
    def shares(self) -> np.ndarray:
        return self._naming[1]

    @property
    def rigid_share(self) -> np.ndarray:
        return self._naming[2]

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega / (2.0 * np.pi)

    def __len__(self) -> int:
        return self.eigenvalues.size

    def select(self, kind: str) -> np.ndarray:
        """Indices (ascending frequency) of the modes of one kind."""
        if kind not in CHANNELS + ("rigid",):
            raise ValueError(f"kind must be one of {CHANNELS + ('rigid',)}, got {kind!r}")
        return np.flatnonzero(np.asarray(self.kind, dtype=object) == kind)

    def table(self) -> str:
        """Printable table: one header line, a rule, then one row per mode."""
        rows = [f"{'mode':>4}  {'frequency [Hz]':>15}  {'omega [rad/s]':>15}  kind",
                f"{'-' * 4}  {'-' * 15}  {'-' * 15}  {'-' * 10}"]
        for i in range(len(self)):
            flag = "  (unstable: omega^2 < 0)" if self.eigenvalues[i] < 0 and self.kind[i] != "rigid" else ""
            rows.append(f"{i + 1:4d}  {self.frequency_hz[i]:15.6e}  {self.omega[i]:15.6e}  {self.kind[i]}{flag}")
        return "\n".join(rows)

    def write_vtk(self, directory, stem: str = "mode", scale: float | None = None, frames: int = 16,
                  modes=None) -> list[Path]:
        """One .pvd animation per mode (``stem_01.pvd``, ...; frames over one period t in [0, 1)) of
        q0 + a sin(2 pi t) phi. ``scale`` is the multiplier a of the mass-normalized shape; None
        makes the largest material-point displacement 10 % of the model size."""
        from ..io.output import write_series

        frames = _count("frames", frames, 10_000, "frames per period")
        idx = range(len(self)) if modes is None else [int(i) for i in np.atleast_1d(modes)]
        for i in idx:
            if not 0 <= i < len(self):
                raise ValueError(f"modes must hold indices in 0..{len(self) - 1}, got {i}")
        if scale is not None and not math.isfinite(float(scale)):
            raise ValueError(f"scale must be a finite number or None, got {scale!r}")
        size = model_size(self.model)
        amp = amplitude(self.model, self.shapes)
        t = np.arange(frames) / frames
        paths = []
        for i in idx:
            a = float(scale) if scale is not None else 0.1 * size / max(amp[i], 1e-300)
            states = [self.state + a * math.sin(2.0 * math.pi * ti) * self.shapes[:, i] for ti in t]
            paths.append(write_series(self.model, states, t, directory, f"{stem}_{i + 1:02d}"))
        return paths


def _default_shift(K: sp.spmatrix, M: sp.spmatrix) -> float:
    """A shift slightly below 0: -1e-10 of the largest diagonal ratio K_ii/M_ii (about omega_max^2).
    Any negative shift orders the non-negative eigenvalues by distance, so this only has to be large
    against the round-off of the rigid modes (about eps omega_max^2) and keeps K - sigma M regular."""
    dk, dm = K.diagonal(), M.diagonal()
    has_mass = dm > 0.0
    ratio = np.max(np.abs(dk[has_mass]) / dm[has_mass]) if np.any(has_mass) else float(np.max(np.abs(dk)))
    return -1e-10 * max(float(ratio), 1e-300)


#: LAPACK's symmetric-definite drivers (``?sygvd``: divide and conquer, every eigenpair; ``?sygvx``: a subset by
#: index), called directly: scipy.linalg.eigh's argument checks cost as much as the solve of a 22 x 22 pencil
_SYGVD = lapack.get_lapack_funcs("sygvd", (np.zeros(1),))
_SYGVX = lapack.get_lapack_funcs("sygvx", (np.zeros(1),))
_POTRF = lapack.get_lapack_funcs("potrf", (np.zeros(1),))


def _largest_of_pencil(A: np.ndarray, B: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The k largest eigenpairs (ascending) of A v = mu B v, B symmetric positive definite; None when B is not
    (LAPACK's info > n: its Cholesky factor does not exist) or LAPACK did not converge (info 1..n): the caller's
    fallbacks take over, as they did for scipy's LinAlgError.

    Both drivers share the Cholesky factor, the reduction to standard form and to tridiagonal form (4/3 n^3); then
    divide and conquer finds all n pairs and back-transforms all n vectors (order n^3 again), the subset driver
    (bisection and inverse iteration) the k wanted ones (order n^2 k, with a larger constant per vector). Measured
    (``benchmarks/modal.py``, the drivers table, k = 12): divide and conquer is faster at n = 22 and 46, the subset
    driver from n = 92, so the subset driver runs where k < n / 4."""
    n = A.shape[0]
    if 4 * k < n:
        mu, V, m, _, info = _SYGVX(A, B, itype=1, jobz="V", range="I", uplo="L", il=n - k + 1, iu=n)
        mu, V = mu[:m], V[:, :m]
    else:
        mu, V, info = _SYGVD(A, B, itype=1, jobz="V", uplo="L")
        mu, V = mu[n - k:], V[:, n - k:]
    return (mu, V) if info == 0 else None


def _dense_pencil(K: np.ndarray, M: np.ndarray, k: int, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Lowest k eigenpairs of K phi = lam M phi (dense), in shift-invert form M phi = mu (K - sigma M) phi,
    lam = sigma + 1/mu. Unlike eigh(K, M), whose absolute error eps lam_max swamps the lowest modes of a
    slender beam (relative 4e-7 for the first bending mode at L/h = 100), this keeps their relative
    accuracy, and a singular M (no rotary inertia: the section vectors carry no mass) only adds
    infinite eigenvalues at mu = 0, which are dropped."""
    got = _largest_of_pencil(M, K - sigma * M, k)
    if got is not None:
        mu, V = got
        finite = mu > 1e-13 * max(float(np.max(np.abs(mu))), 1e-300)
        return sigma + 1.0 / mu[finite][::-1], V[:, finite][:, ::-1]
    # K - sigma M indefinite: the state is beyond a stability limit (negative eigenvalues)
    try:
        return sl.eigh(K, M, subset_by_index=[0, k - 1])
    except sl.LinAlgError:
        pass
    # ... and M singular as well: the general eigensolver, keeping the finite real eigenvalues
    lam, V = sl.eig(K, M)
    ok = np.isfinite(lam) & (np.abs(lam.imag) <= 1e-8 * np.maximum(np.abs(lam.real), 1.0))
    lam, V = lam.real[ok], V.real[:, ok]
    order = np.argsort(lam)[:k]
    return lam[order], V[:, order]


def coupling_components(K: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Labels (n,) of the connected components of the graph of the entries of K and M (dense, symmetric) above
    round-off: coordinates i, j are joined where |K_ij| > eps max|K| or |M_ij| > eps max|M|. Each label is the smallest
    coordinate of its component.

    Why dropping the rest is exact to the solver's own accuracy: LAPACK's symmetric-definite eigensolver is backward
    stable, its computed eigenpairs are exact for a pencil (K + E, M + F) with ||E||_2 <= p(n) eps ||K||_2,
    ||F||_2 <= p(n) eps ||M||_2, p(n) a modestly growing function of n (Anderson et al., LAPACK Users' Guide, 3rd ed.
    1999, sections 4.7 and 4.10; Golub & Van Loan, Matrix Computations, 4th ed. 2013, sections 8.4 and 8.7). The
    dropped entries form a symmetric D with ||D||_2 <= ||D||_F <= n eps max|K| <= n eps ||K||_2 (max|K_ij| <= ||K||_2),
    a perturbation of the same order, so the block solve is as accurate as the full one. In a straight reference
    state the cross terms are exact zeros (a beam along x: axial, bending in each plane and torsion decouple); in
    a curved one (an arc) everything couples and there is one component.

    Min-label propagation over the edges with pointer jumping (lab <- lab[lab]): labels only fall and stay within
    their component, and at the fixed point every edge joins equal labels, a few passes for a chain of elements."""
    n = K.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    eps = np.finfo(float).eps
    aK, aM = np.abs(K), np.abs(M)
    mask = aK > eps * float(aK.max())
    mask |= aM > eps * float(aM.max())
    rows, cols = np.divmod(np.flatnonzero(mask | mask.T), n)        # np.nonzero of a 2-d mask is slower
    lab = np.arange(n)
    while True:
        new = lab.copy()
        np.minimum.at(new, rows, lab[cols])
        new = new[new]
        if np.array_equal(new, lab):
            return lab
        lab = new


def _block_pencil(K: np.ndarray, M: np.ndarray, k: int, sigma: float,
                  labels: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``_dense_pencil`` on each coupling component (``coupling_components``) separately: the same lowest k
    eigenpairs (each component gives its lowest min(k, size), merged ascending; a stable sort keeps components in
    coordinate order among equal eigenvalues), at the cost of the blocks: 22 x 22 pencils instead of one 67 x 67
    for a straight cable of 11 elements.

    Two exact savings. Components with identical matrices (bending in y and z of a square section) are solved
    once: equal input, equal eigenpairs. And once k eigenvalues are known, tau the k-th lowest, a component whose
    K_c - tau M_c has a Cholesky factor (positive definite) has no eigenvalue at or below tau (Sylvester's law of
    inertia; Parlett, The Symmetric Eigenvalue Problem, 1998, section 3.3), so it holds none of the lowest k and is
    not solved (the axial block of a slender cable). Components are taken in the order of min_i K_ii / M_ii, the
    Rayleigh quotient of a unit vector, an upper bound of their lowest eigenvalue: the low ones come first."""
    labels = coupling_components(K, M) if labels is None else labels
    n = K.shape[0]
    order = np.argsort(labels, kind="stable")
    sorted_labels = labels[order]
    starts = np.flatnonzero(sorted_labels[1:] != sorted_labels[:-1]) + 1
    if starts.size == 0:
        return _dense_pencil(K, M, k, sigma)
    groups = [order[a:b] for a, b in zip([0] + starts.tolist(), starts.tolist() + [n])]
    dm = np.diagonal(M)
    bound = np.full(n, np.inf)
    np.divide(np.diagonal(K), dm, out=bound, where=dm > 0.0)
    first = np.minimum.reduceat(bound[order], np.concatenate(([0], starts)))
    solved: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    blocks: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    lams: list[np.ndarray] = []
    count = 0
    for c in np.argsort(first, kind="stable").tolist():
        idx = groups[c]
        Kc, Mc = K.take(idx, 0).take(idx, 1), M.take(idx, 0).take(idx, 1)
        if count >= k:
            tau = float(np.partition(np.concatenate(lams), k - 1)[k - 1])
            if _POTRF(Kc - tau * Mc, lower=1, clean=0)[1] == 0:
                continue                     # every eigenvalue of this component lies above tau
        blocks[c] = (Kc, Mc)
        got = next((solved[o] for o in solved if blocks[o][0].shape == Kc.shape and np.array_equal(blocks[o][0], Kc)
                    and np.array_equal(blocks[o][1], Mc)), None)
        solved[c] = got if got is not None else _dense_pencil(Kc, Mc, min(k, Kc.shape[0]), sigma)
        lams.append(solved[c][0])
        count += solved[c][0].size
    keys = sorted(solved)                    # coordinate order of the components: the tie-break among equal values
    lam = np.concatenate([solved[c][0] for c in keys])
    pick = np.argsort(lam, kind="stable")[:k]
    V = np.zeros((n, lam.size))              # every solved pair in full coordinates, then the k picked columns
    start = 0
    for c in keys:
        Vc = solved[c][1]
        V[groups[c], start:start + Vc.shape[1]] = Vc
        start += Vc.shape[1]
    return lam[pick], V.take(pick, 1)


def _use_dense(n: int, k: int, dense: bool | None, settings: ModalSettings) -> bool:
    """The dense solver up to ``settings.dense_limit`` coordinates (or for nearly all modes), unless forced."""
    return (n <= settings.dense_limit or k >= n - 1) if dense is None else bool(dense)


def _sparse_or_dense(n: int, sparse, dense, settings: ModalSettings, stacklevel: int = 3):
    """``sparse()`` (ARPACK's eigsh), and the dense ``dense()`` when it fails, up to ``settings.dense_max``
    coordinates (beyond, SolverError): the one fallback of both analyses. Returns (result, method)."""
    try:
        return sparse(), "eigsh"
    except (spla.ArpackError, spla.ArpackNoConvergence, RuntimeError, ValueError) as exc:
        if n > settings.dense_max:
            raise SolverError(f"eigsh failed ({exc}) and {n} free coordinates are too many for the dense "
                              f"fallback (limit {settings.dense_max})") from exc
        warnings.warn(f"eigsh failed ({exc}); falling back to the dense solver", RuntimeWarning,
                      stacklevel=stacklevel + 1)
    return dense(), "dense"


def start_vector(n: int) -> np.ndarray:
    """ARPACK's starting vector: fixed pseudo-random entries (a local generator, seed 0), so that the sparse
    eigensolver returns the same eigenpairs on every run (its default draws a new random start each call, which
    turns degenerate pairs differently from run to run). Random rather than constant: a constant start vector is
    orthogonal to every antisymmetric mode of a symmetric structure, which a Krylov method then finds only
    through round-off (Saad, Numerical Methods for Large Eigenvalue Problems, 2011, section 4.3)."""
    return np.random.default_rng(0).standard_normal(n)


def _eigen_lowest(K: sp.csc_matrix, M: sp.csc_matrix, k: int, sigma: float | None, dense: bool | None,
                  settings: ModalSettings = _DEFAULTS):
    n = K.shape[0]
    s = _default_shift(K, M) if sigma is None else float(sigma)
    if _use_dense(n, k, dense, settings):
        lam, V = _block_pencil(K.toarray(), M.toarray(), k, s)
        return lam, V, "dense"
    (lam, V), method = _sparse_or_dense(n, lambda: spla.eigsh(K, k=k, M=M, sigma=s, which="LM",
                                                              v0=start_vector(n)),
                                        lambda: _block_pencil(K.toarray(), M.toarray(), k, s), settings)
    return lam, V, method


def solve_modes(model, k: int = 10, state=None, sigma: float | None = None, rotary: bool | None = None, *,
                load_factor: float | None = None, dense: bool | None = None,
                settings: ModalSettings | None = None) -> Modes:
    """Lowest k natural modes of K_t(q) phi = omega^2 M phi with the constant mass matrix (eq. 24),
    K_t the Hessian of the strain energy minus the load Jacobian (moments) at ``state`` (None: the
    unloaded reference state; a StaticResult or an (n,) array: loaded with factor 1, or ``load_factor``),
    reduced to the free coordinates by the model's condensation (T^T K T, T^T M T).

    ``sigma``: shift of the shift-invert solver (default slightly below 0, so that the rigid modes of
    a free beam are found); ``rotary``: include the rotary inertia of the section (None: the model's
    switch); ``dense``: force (True) or forbid (False) the dense solver, default dense up to
    ``settings.dense_limit`` free coordinates, and as fallback when eigsh fails."""
    settings = _settings(settings)
    q, lam = _resolve_state(model, state, load_factor)
    if sigma is not None and not (math.isfinite(float(sigma))):
        raise ValueError(f"sigma must be a finite number or None, got {sigma!r}")
    rotary = model.rotary_inertia if rotary is None else bool(rotary)
    nz = model.condensation().free.size
    k = _count("k", k, nz) if nz else k
    if nz and _use_dense(nz, k, dense, settings):
        # the mass's pattern data (the sparse matrix is built only if the modes' names are read: Modes.mass)
        cond, K, M = _reduced_dense(model, q, lam, model.mass_data(rotary=rotary))
        ev, V = _block_pencil(K, M, k, _default_shift(K, M) if sigma is None else float(sigma))
        method = "dense"
    else:
        cond, T, K, M = _reduced(model, q, lam, model.mass_matrix(rotary=rotary))
        k = _count("k", k, cond.free.size)
        ev, V, method = _eigen_lowest(K, M, k, sigma, dense, settings)
    order = np.argsort(ev, kind="stable")
    ev, V = ev[order], V[:, order]
    # mass-normalize and fix the sign (largest coordinate positive) so results are reproducible
    V = V / np.sqrt(np.einsum("ik,ik->k", V, M @ V))
    V = V * np.where(V[np.argmax(np.abs(V), axis=0), np.arange(V.shape[1])] < 0.0, -1.0, 1.0)
    # the names (Modes.kind, shares, rigid_share) are computed when first read
    return Modes(model, q, ev, cond.lift(V), method, rotary, settings)


# ---- naming the modes -------------------------------------------------------------------------
def _gauss_fields(beam, X: np.ndarray, gp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The field's vectors r0, r_y, r_z (3, m, 3, k) at the Gauss points gp (p,) of every element (m = elements p,
    element-major, along the beam) for a batch of beam coordinate columns X (ndofs, k), and the x-derivative of r0
    of the first column (m, 3): one gather and one batched product (per element: the (4 p, ns) rows of the values
    of r0, r_y, r_z and of r0's derivative times the element's (ns, 3 k) coordinates) for all points and columns."""
    fam = beam.family
    nel, p, k = beam.elements, gp.size, X.shape[1]
    le = np.diff(beam.s_nodes)[:, None]
    dofs = fam.per_node * np.arange(nel)[:, None] + np.arange(fam.element_dofs)[None, :]
    Xe = X[dofs].reshape(nel, fam.ns, 3 * k)
    cols = fam.scalar_columns()[:, None, None]
    N0 = fam.scalar_shape(gp[None, :], le, 0)                                          # (ns, nel, p)
    rows = np.concatenate([N0 * (cols == 0), N0 * (cols == 1), N0 * (cols == 2),
                           fam.scalar_shape(gp[None, :], le, 1) * (cols == 0)], axis=2)     # (ns, nel, 4 p)
    Y = np.matmul(rows.transpose(1, 2, 0), Xe).reshape(nel, 4, p, 3, k)
    F = Y[:, :3].transpose(1, 0, 2, 3, 4).reshape(3, nel * p, 3, k)
    return F, Y[:, 3, :, :, 0].reshape(nel * p, 3)


#: the permutation symbol eps_abc: (u x v)_a = eps_abc u_b v_c
_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[[0, 1, 2], [1, 2, 0], [2, 0, 1]] = 1.0
_LEVI_CIVITA[[0, 1, 2], [2, 0, 1], [1, 2, 0]] = -1.0


def _rigid_motions(model, q: np.ndarray) -> np.ndarray:
    """The six rigid-body velocity fields of state q (n, 6): translations along e_i, and rotations
    theta e_i x (r - c) of positions, theta e_i x v of the gradient vectors r_x, r_y, r_z."""
    R = np.zeros((model.n, 6))
    states = [model.beam_state(q, b).reshape(b.nodes, b.family.nvec, 3) for b in model.beams]
    c = np.concatenate([X[:, 0] for X in states]).mean(axis=0)
    E = np.eye(3)
    for b, X in zip(model.beams, states):
        X = X.copy()
        X[:, 0] -= c
        blk = np.zeros((b.nodes, b.family.nvec, 3, 6))
        blk[:, 0, :, :3] = E
        blk[..., 3:] = np.einsum("aic,nvc->nvai", _LEVI_CIVITA, X)          # (e_i x X)_a = eps_aic X_c
        o = model.offset(b)
        R[o:o + b.ndofs] = blk.reshape(b.ndofs, 6)
    return R


def _classify(model, q: np.ndarray, shapes: np.ndarray, M: sp.spmatrix) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic-energy shares (k, 5) of each mode per channel and its rigid-body share (k,).

    At Gauss points along every beam the mode's centre-line velocity dr0 and section-vector
    velocities dr_y, dr_z are resolved in the section triad (t, n, b) of the state (t along r_x,
    n, b by Gram-Schmidt of r_y, r_z, eqs. 5-7) and weighted with the section's inertia:
    axial rho A (dr0.t)^2; bending about y (deflection along b) rho A (dr0.b)^2 + rho I_y (dr_z.t)^2;
    bending about z rho A (dr0.n)^2 + rho I_z (dr_y.t)^2; torsion rho I_p theta^2 and section
    rho (I_z (dr_y.n)^2 + I_y (dr_z.b)^2 + I_p gamma^2), theta and gamma the antisymmetric and
    symmetric parts of (dr_y.b, -dr_z.n): the in-plane spin and shear of the section.
    On a cable (no section vectors, no rotary inertia) only the centre-line terms count, resolved in its
    display frame (rotation-minimizing, ``ancf_fem.energy.cable.frames_along``): axial, bending-y, bending-z."""
    from ..post.kinematics import section_triad

    k = shapes.shape[1]
    energy = np.zeros((k, len(CHANNELS)))
    gp, gw = gauss_legendre(4)
    for b in model.beams:
        w = (np.diff(b.s_nodes)[:, None] * gw[None, :]).ravel()
        F, rx0 = _gauss_fields(b, np.column_stack([model.beam_state(q, b), model.beam_state(shapes, b)]), gp)
        r00, ry0, rz0 = F[..., 0]
        if b.family.has_section:
            _, n, bn = section_triad(ry0, rz0)
            frame = np.stack([rx0 / np.linalg.norm(rx0, axis=1, keepdims=True), n, bn], axis=-1)
        else:
            from ..energy.cable import frames_along
            frame = frames_along(b, r00, rx0)           # columns (t, n, b), t = r_x / |r_x| as above
        # P[g, m, j, mode]: velocity of vector g (r0, r_y, r_z) along frame axis j (t, n, b)
        P = np.einsum("gmck,mcj->gmjk", F[..., 1:], frame)
        (d0t, d0n, d0b), (dyt, dyn, dyb), (dzt, dzn, dzb) = P.transpose(0, 2, 1, 3)
        sec = b.section
        dens = np.empty((len(CHANNELS),) + d0t.shape)          # (5, m, k)
        dens[0] = sec.area * d0t ** 2
        dens[1] = sec.area * d0b ** 2 + sec.Iy * dzt ** 2
        dens[2] = sec.area * d0n ** 2 + sec.Iz * dyt ** 2
        dens[3] = sec.Ip * (0.5 * (dyb - dzn)) ** 2           # theta: the in-plane spin of the section
        dens[4] = sec.Iz * dyn ** 2 + sec.Iy * dzb ** 2 + sec.Ip * (0.5 * (dyb + dzn)) ** 2     # gamma: its shear
        energy += b.material.rho * np.einsum("cmk,m->kc", dens, w)
    shares = energy / np.maximum(energy.sum(axis=1, keepdims=True), 1e-300)
    R = _rigid_motions(model, q)
    MR = M @ R
    G = R.T @ MR
    # M-orthogonal projection on the rigid motions; lstsq copes with a rank-deficient G
    # (no rotary inertia: the spin of a straight beam about its axis carries no mass)
    RMs = MR.T @ shapes
    coef = np.linalg.lstsq(G, RMs, rcond=1e-10)[0]
    norm2 = np.einsum("ik,ik->k", shapes, M @ shapes)
    rigid = np.einsum("ik,ik->k", coef, RMs) / np.maximum(norm2, 1e-300)
    return shares, rigid


# ---- linear buckling ------------------------------------------------------------------------
@dataclass
class Buckling:
    """Critical load factors (ascending, positive) of the model's loads and their buckling shapes
    (n, k), each scaled to a largest material-point displacement of 1. ``prebuckling`` is the
    linear path direction dq/dlambda (n,) about ``state``; ``load_factors`` multiply the model's
    loads in full (they include the factor of a pre-loaded state).

    ``retained_stiffness`` (k,): phi^T K_t phi on the linearized path at the critical load over
    phi^T K0 phi (near 0 for membrane pre-buckling, e.g. a column; under bending it is large because the
    full tangent on a linearized path holds the spurious stretch of linearized rotations, which the
    classical K_G leaves out: informative only). ``prebuckling_rotation`` (k,): the largest section
    rotation of the linear pre-buckling path at each factor; ``reliable`` (k,): it is below the
    rotation limit of ``solve_buckling``. With ``method == "path"`` the factors are the critical points
    of the nonlinear path (``critical_points``)."""

    model: object
    state: np.ndarray
    load_factors: np.ndarray
    shapes: np.ndarray
    prebuckling: np.ndarray
    retained_stiffness: np.ndarray
    method: str
    prebuckling_rotation: np.ndarray | None = None
    reliable: np.ndarray | None = None
    critical_points: list = field(default_factory=list)
    load_share: np.ndarray | None = None
    limit_estimate: float = math.inf

    def __len__(self) -> int:
        return self.load_factors.size

    def table(self) -> str:
        """Printable table: one header line, a rule, then one row per buckling mode."""
        rows = [f"{'mode':>4}  {'load factor':>15}  {'retained stiffness':>18}", f"{'-' * 4}  {'-' * 15}  {'-' * 18}"]
        ok = self.reliable if self.reliable is not None else np.ones(len(self), bool)
        rows += [f"{i + 1:4d}  {f:15.8e}  {r:18.3e}{'' if good else '  (unreliable: use method=path)'}"
                 for i, (f, r, good) in enumerate(zip(self.load_factors, self.retained_stiffness, ok))]
        if not len(self):
            rows.append("   -  no positive critical load (the loads do not destabilize the model)")
        return "\n".join(rows)


def central_step(model, q: np.ndarray, u: np.ndarray) -> float:
    """Step h of the central difference along u: h u moves material points by 1 % of the model size.
    For the continuum energy (polynomial of degree 4 in q) any h is exact and a large one only keeps
    the round-off eps |K| / h small; for other energies the error is O(h^2)."""
    amp = float(amplitude(model, u[:, None])[0])
    rel = 1e-2 if model.elastic == "continuum" else 1e-4
    return rel * model_size(model) / max(amp, 1e-300)


def geometric_stiffness(model, q: np.ndarray, u: np.ndarray, lam: float, h: float) -> sp.csr_matrix:
    """d/de of K_t(q + e u, lam + e) at e = 0 without the initial-displacement terms, K_t = d2U/dq2 - lam dQ/dq:
    the classical initial-stress matrix of the stresses of the linearized pre-buckling strain
    (``Model.stress_stiffness``, from the elastic model's evaluator; REMEDIES.md section 3) plus the load
    stiffness of state-dependent loads, -dQ/dq - lam d(dQ/dq)/de (moments: a rational function of q,
    differenced with a step 1e-4 h of its own). The full directional derivative of the energy's tangent would
    add EA and kGA times the pre-buckling rotation (a linearized rotation stretches an ANCF slope) without the
    second-order terms that cancel them: a spurious softening under bending-dominated pre-buckling states."""
    KG = model.stress_stiffness(q, u)
    if model.has_moments:
        hl = 1e-4 * h
        Jp, Jm = _load_jacobian(model, q + hl * u), _load_jacobian(model, q - hl * u)
        KG = KG - _load_jacobian(model, q) - lam * (Jp - Jm) / (2.0 * hl)
    return sp.csr_matrix(KG)


def _prebuckling_rotation(model, q: np.ndarray, u: np.ndarray) -> float:
    """Largest rotation per unit load factor of a nodal gradient vector (r_x, r_y, r_z) along the linear pre-buckling
    path u: |du_perp| / |v| with du_perp the part of du normal to v (stretching is not rotation)."""
    out = 0.0
    for b in model.beams:
        fam = b.family
        V = model.beam_state(q, b).reshape(b.nodes, fam.nvec, 3)
        dV = model.beam_state(u, b).reshape(b.nodes, fam.nvec, 3)
        for name in (v for v in ("r_x", "r_y", "r_z") if v in fam.nodal_vectors):    # the cable has r_x only
            i = fam.index(name)
            v, dv = V[:, i], dV[:, i]
            n2 = np.maximum(np.einsum("ij,ij->i", v, v), 1e-300)
            perp = dv - (np.einsum("ij,ij->i", dv, v) / n2)[:, None] * v
            out = max(out, float(np.max(np.linalg.norm(perp, axis=1) / np.sqrt(n2))))
    return out


#: linear buckling neglects the pre-buckling deformation: a factor whose pre-buckling rotation exceeds this is flagged
ROTATION_LIMIT = 0.05
#: ... and a mode on which the load does work (a limit point: |phi.f| / (|phi| |f|) above this, scaled coordinates)
#: ... and a factor at which the pre-buckling path has lost this share of its own stiffness (second-order estimate)
SOFTENING_LIMIT = 0.05


def solve_buckling(model, k: int = 3, state=None, *, load_factor: float | None = None,
                   dense: bool | None = None, method: str = "linear", path_limit: float | None = None,
                   rotation_limit: float = ROTATION_LIMIT, settings: ModalSettings | None = None) -> Buckling:
    """Linear buckling (K0 + dlam K_G) phi = 0 under the model's loads about ``state`` (None: the
    reference state, unloaded; a StaticResult or array: loaded with factor 1 or ``load_factor`` lam0).

    K0 = T^T K_t(q0, lam0) T; the linear pre-buckling path dq/dlam = T z + (target - base) solves
    T^T K_t T z = T^T (Q_ext - K_t (target - base)) (prescribed coordinates ramp as in statics);
    K_G = T^T dK_t/dlam T along it (the moments' load Jacobian enters with the load, i.e. here).
    Returns the k smallest positive factors, as multiples lam0 + dlam of the model's loads.

    K_G is the classical initial-stress matrix of the linearized pre-buckling strain plus the load
    stiffness of moments (``geometric_stiffness``; REMEDIES.md section 3), for every elastic model.

    Reliability. Linear buckling neglects the pre-buckling deformation; its relative error is of the order
    of the pre-buckling rotation at the critical load (for lateral-torsional buckling the pre-buckling
    curvature raises M_cr by about theta / pi; a shallow arch's limit point is a pure pre-buckling
    effect). ``prebuckling_rotation`` holds that rotation per factor; a factor whose rotation exceeds
    ``rotation_limit`` (0.05 rad: about 2 % for lateral-torsional buckling) is flagged unreliable, and so
    is a mode on which the load does work (load share above ``LOAD_SHARE_LIMIT``): that is a limit point,
    which exists only through the nonlinearity of the pre-buckling path (a shallow arch: linear buckling
    measured 2.3 x the path's limit load), and a factor at which the pre-buckling path has lost more than
    ``SOFTENING_LIMIT`` (5 %) of its own stiffness (``limit_estimate``: the second-order estimate of the
    path's limit point, ``_path_limit_estimate``); a warning names ``method="path"``.

    ``method="path"``: the critical points of the nonlinear path instead (``solve_arclength`` from the
    reference state with inertia monitoring, ``ancf_fem.solvers.critical``, up to ``path_limit`` times the loads,
    default 1.5 x the lowest linear factor or 10 without one): the k first limit or bifurcation points,
    located to 1e-4, with their modes; ``critical_points`` holds them."""
    if method not in ("linear", "path"):
        raise ValueError(f"method must be 'linear' or 'path', got {method!r}")
    if not (math.isfinite(float(rotation_limit)) and rotation_limit > 0.0):
        raise ValueError(f"rotation_limit must be a positive angle in radians, got {rotation_limit!r}")
    if path_limit is not None and not (math.isfinite(float(path_limit)) and path_limit > 0.0):
        raise ValueError(f"path_limit must be a positive load factor or None, got {path_limit!r}")
    settings = _settings(settings)
    route = method                  # "method" below names the eigensolver, as in the result's field
    if route == "path" and (state is not None or load_factor is not None):
        raise ValueError("method='path' follows the path from the reference state: pass neither state nor load_factor")
    q, lam0 = _resolve_state(model, state, load_factor)
    Kt = _tangent(model, q, lam0)                 # once: reduced below and used for the pre-buckling load
    cond, T, K0, _ = _reduced(model, q, lam0, tangent=Kt)
    nz = cond.free.size
    k = _count("k", k, nz)
    f = model.external_force(q)
    ramp = cond.target - cond.base
    rhs = T.T @ (f - Kt @ ramp)
    if not np.any(rhs):
        raise ValueError("the model has no loads (and no prescribed motion): nothing can buckle")
    try:
        lu = spla.splu(K0)
    except RuntimeError as exc:
        raise SolverError(f"the tangent stiffness about the state is singular ({exc}): the model has rigid "
                          "modes or the state is already at a stability limit") from exc
    u = np.asarray(T @ lu.solve(rhs)) + ramp
    KG = _symmetric(T.T @ geometric_stiffness(model, q, u, lam0, central_step(model, q, u)) @ T,
                    "the geometric stiffness")
    # K0 phi = dlam (-K_G) phi, K0 positive definite: solve -K_G phi = mu K0 phi, dlam = 1/mu, so
    # the smallest positive factors are the largest positive mu (well separated, quick to converge)
    def dense_solve():
        try:
            return sl.eigh(-KG.toarray(), K0.toarray())
        except sl.LinAlgError as exc:
            raise SolverError(f"the tangent stiffness about the state is not positive definite ({exc}): "
                              "the state is beyond a stability limit") from exc

    def sparse_solve():
        Minv = spla.LinearOperator(K0.shape, matvec=lu.solve, dtype=float)
        return spla.eigsh(-KG, k=min(k + 2, nz - 1), M=K0, Minv=Minv, which="LA", v0=start_vector(nz))

    if _use_dense(nz, k, dense, settings):
        (mu, V), method = dense_solve(), "dense"
    else:
        (mu, V), method = _sparse_or_dense(nz, sparse_solve, dense_solve, settings, stacklevel=2)
    keep = mu > 1e-12 * max(float(np.max(np.abs(mu))), 1e-300)
    mu, V = mu[keep], V[:, keep]
    order = np.argsort(mu)[::-1][:k]
    dlam, V = 1.0 / mu[order], V[:, order]
    shapes = np.asarray(T @ V).reshape(model.n, -1)
    if shapes.shape[1]:
        shapes = shapes / amplitude(model, shapes)
        shapes *= np.where(shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])] < 0.0, -1.0, 1.0)
    limit = lam0 + _path_limit_estimate(model, T, K0, q, u, lam0, lu.solve(rhs))
    if route == "path":          # the path's critical points replace the linear diagnostics below
        first = min(float(dlam[0]) + lam0 if dlam.size else math.inf, limit)
        return _path_buckling(model, k, q, u, first, path_limit)
    retained = np.array([_retained(model, T, q, u, lam0, d, K0, v) for d, v in zip(dlam, V.T)])
    rotation = np.abs(dlam) * _prebuckling_rotation(model, q, u)
    # the load's share in each mode (Jacobi-scaled coordinates, as in ancf_fem.solvers.critical): a loaded mode is a
    # limit point, which comes from the nonlinearity of the pre-buckling path that linear buckling drops
    d = jacobi_scale(K0.diagonal())
    fs = d * rhs
    Vs = V / d[:, None]
    share = np.abs(Vs.T @ fs) / np.maximum(np.linalg.norm(Vs, axis=0) * np.linalg.norm(fs), 1e-300)
    softening = dlam / (limit - lam0)                   # 0 when the pre-buckling path does not soften
    suspect = (rotation > rotation_limit) | (share > LOAD_SHARE_LIMIT) | (softening > SOFTENING_LIMIT)
    if np.any(suspect):
        def reason(f, r, sh, so):
            if so > SOFTENING_LIMIT:
                return (f"{f:.6g}: the pre-buckling path softens, its own stiffness is down by {100 * min(so, 1.0):.0f} % "
                        f"there (second-order estimate of its limit point: {limit:.4g})")
            if sh > LOAD_SHARE_LIMIT:
                return f"{f:.6g}: the load works on the mode (a limit point, load share {sh:.2g})"
            return f"{f:.6g}: the pre-buckling path rotates the sections by {r:.3g} rad"
        why = "; ".join(reason(f, r, sh, so) for f, r, sh, so, bad in
                        zip(lam0 + dlam, rotation, share, softening, suspect) if bad)
        warnings.warn(f"linear buckling factors are unreliable ({why}); linear buckling neglects the pre-buckling "
                      "deformation: use solve_buckling(..., method='path') for the critical points of the "
                      "nonlinear path", RuntimeWarning, stacklevel=2)
    out = Buckling(model, q, lam0 + dlam, shapes, u, retained, method, rotation, ~suspect)
    out.load_share, out.limit_estimate = share, limit
    return out


def _path_limit_estimate(model, T, K0, q, u, lam0, uz) -> float:
    """Second-order estimate of the pre-buckling path's own limit point, dlam_u = -u.K0 u / u.K1 u with K1 = dK_t/dlam
    along the linear path (the full directional derivative, initial-displacement terms included: the stiffness of the
    path in its own direction, u.K_t(q + lam u) u = u.K0 u + lam u.K1 u + ...); inf when the path does not soften.
    It is what linear buckling cannot see: a shallow arch's snap-through (measured 1.82 against a first linear factor
    4.15). In pure bending or compression u.K1 u is about zero (no spurious value from the stretch of linearized
    rotations: it enters u.K1 u only through odd section moments)."""
    h = central_step(model, q, u)
    Ku = (_tangent(model, q + h * u, lam0 + h) @ u - _tangent(model, q - h * u, lam0 - h) @ u) / (2.0 * h)
    a, b = float(uz @ (K0 @ uz)), float(u @ Ku)
    return a / -b if b < 0.0 else math.inf


def _path_buckling(model, k: int, q: np.ndarray, u: np.ndarray, first: float, path_limit) -> Buckling:
    """The first k critical points of the nonlinear path from the reference state (method="path")."""
    from .static import solve_arclength

    lam_max = float(path_limit) if path_limit is not None else (1.5 * first if math.isfinite(first) else 10.0)
    res = solve_arclength(model, lam_max=lam_max, max_steps=400, critical=True, stop_after=k)
    pts = res.critical_points[:k]
    if len(pts) < k:
        warnings.warn(f"method='path': {len(pts)} of {k} critical points found up to load factor {res.load_factors[-1]:.6g} "
                      f"(path_limit {lam_max:.6g}); raise path_limit for more", RuntimeWarning, stacklevel=3)
    shapes = np.column_stack([p.mode for p in pts]) if pts else np.zeros((model.n, 0))
    factors = np.array([p.load_factor for p in pts])
    out = Buckling(model, q, factors, shapes, u, np.full(factors.size, np.nan), "path",
                   np.full(factors.size, np.nan), np.ones(factors.size, bool))
    out.critical_points = pts
    return out


def _retained(model, T, q, u, lam0, dlam, K0, v) -> float:
    """v^T T^T K_t(q + dlam u, lam0 + dlam) T v / v^T K0 v: what the tangent on the linearized path
    still has at the predicted load, in the buckling mode (0 when the linear analysis is exact)."""
    Kt = _tangent(model, q + dlam * u, lam0 + dlam)
    w = T @ v
    return float(w @ (Kt @ w)) / float(v @ (K0 @ v))
