"""Element self-checks: rigid-motion invariance, six zero eigenvalues of a free element, tangent vs. differences."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..fe.geometry import Beam
from ..model import Model

#: a rigid motion may leave at most this equivalent strain (energy) or force / EA: round-off only
RIGID_LIMIT = 1e-9
#: an eigenvalue below this fraction of the largest counts as zero
ZERO_EIGENVALUE = 1e-9
#: largest relative difference between the tangent and its central finite differences
TANGENT_LIMIT = 1e-6


@dataclass
class Check:
    """One self-check: the measured value against its limit; status "pass", "fail" or "skip"."""

    name: str
    value: float
    limit: float
    status: str
    detail: str = ""

    @property
    def passed(self) -> bool:
        return self.status != "fail"


def large_rotation(rng: np.random.Generator) -> np.ndarray:
    """A random rotation (3, 3) by an angle between 1 rad and pi about a random axis."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return Rotation.from_rotvec(rng.uniform(1.0, np.pi) * axis).as_matrix()


def rigid_motion(q: np.ndarray, R: np.ndarray, c: np.ndarray, nvec: int = 4) -> np.ndarray:
    """Nodal coordinates (n,) moved rigidly: positions to R r + c, gradients (r_x, r_y, r_z, ...) to R v; ``nvec``
    nodal vectors per node, the first a position (4: the paper's element; a model: ``model_rigid_motion``)."""
    v = np.asarray(q, dtype=float).reshape(-1, nvec, 3) @ R.T
    v[:, 0, :] += c
    return v.reshape(-1)


def model_rigid_motion(model: Model, q: np.ndarray, R: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``rigid_motion`` beam by beam, each with its element family's nodal vectors."""
    return np.concatenate([rigid_motion(model.beam_state(q, b), R, c, b.family.nvec) for b in model.beams])


def _stiffness_scales(model: Model) -> tuple[float, float]:
    """Largest axial stiffness EA (a force) and the sum of EA L (an energy) over the beams."""
    EA = [b.material.E * b.section.area for b in model.beams]
    return max(EA), sum(ea * b.length for ea, b in zip(EA, model.beams))


def check_rigid_motion(model: Model, rng: np.random.Generator) -> list[Check]:
    """Energy and elastic force at a large random rigid motion of the reference: both must vanish. The
    energy is reported as the equivalent strain sqrt(2 U / sum EA L), the force as max |dU/dq| / EA."""
    q0 = model.reference_state()
    size = max(b.length for b in model.beams)
    q = model_rigid_motion(model, q0, large_rotation(rng), rng.normal(size=3) * size)
    U, dU, _ = model.internal(q, 1)
    EA, EAL = _stiffness_scales(model)
    strain = float(np.sqrt(2.0 * abs(U) / EAL))
    force = float(np.max(np.abs(dU)) / EA)
    return [Check("rigid motion: strain energy", strain, RIGID_LIMIT, "pass" if strain <= RIGID_LIMIT else "fail",
                  f"U = {U:.3e} J, as equivalent strain"),
            Check("rigid motion: elastic force", force, RIGID_LIMIT, "pass" if force <= RIGID_LIMIT else "fail",
                  f"max |dU/dq| = {force * EA:.3e}, over EA")]


def _terms_off(model: Model) -> list[str]:
    terms = model.structural_terms
    if model.elastic != "structural" or terms is None:
        return []
    # shear off is the Euler-Bernoulli variant: its nodal tie leaves no zero-energy mode
    return [name for name in ("axial", "bending", "torsion", "section") if not getattr(terms, name)]


def one_element(model: Model) -> Model:
    """A model of the first element of the model's first beam, free, with the model's energy settings."""
    b = model.beams[0]
    element = Beam(f"{b.name}[0]", b.s_nodes[:2] - b.s_nodes[0], b.reference[:2], b.section, b.material,
                   order=b.order, element=b.element)
    return Model([element], elastic=model.elastic, poisson_remedy=model.poisson_remedy,
                 shear_correction=model.shear_correction, axial_points=model.axial_points,
                 rotary_inertia=model.rotary_inertia, structural_terms=model.structural_terms,
                 structural_stiffness=model.structural_stiffness)


def check_element_eigenvalues(model: Model) -> Check:
    """The tangent of one free element at its reference state has exactly six zero eigenvalues, the
    rigid-body motions (three translations, three infinitesimal rotations), and no others; five on the cable,
    whose straight reference does not move under a rotation about its own axis (r and r_x lie on it)."""
    expected = 6 if model.beams[0].family.has_section else 5
    name = f"one element: {expected} zero eigenvalues"
    off = _terms_off(model)
    if off and model.beams[0].family.has_section:
        return Check(name, float("nan"), expected, "skip",
                     f"structural terms off ({', '.join(off)}) leave zero-energy modes of their own")
    m1 = one_element(model)
    K = m1.tangent_stiffness(m1.reference_state()).toarray()
    ev = np.sort(np.abs(np.linalg.eigvalsh(0.5 * (K + K.T))))
    zeros = int(np.sum(ev <= ZERO_EIGENVALUE * ev[-1]))
    return Check(name, zeros, expected, "pass" if zeros == expected else "fail",
                 f"|lambda_{expected}| / lambda_max = {ev[expected - 1] / ev[-1]:.1e}, "
                 f"lambda_{expected + 1} / lambda_max = {ev[expected] / ev[-1]:.1e}")


def _roll(q: np.ndarray, angle: float) -> np.ndarray:
    """Nodal coordinates (n,) with the section pair of every node turned in its plane:
    r_y -> c r_y + s r_z, r_z -> -s r_y + c r_z (the same body, its section axes rolled)."""
    v = np.asarray(q, dtype=float).reshape(-1, 4, 3).copy()
    c, s = np.cos(angle), np.sin(angle)
    v[:, 2], v[:, 3] = c * v[:, 2] + s * v[:, 3], -s * v[:, 2] + c * v[:, 3]
    return v.reshape(-1)


def check_roll_invariance(model: Model, rng: np.random.Generator) -> Check:
    """One element, deformed at random, and the same element with its section axes rolled (reference and
    state alike) by five angles: an isotropic section must store the same energy. Applies to the
    structural model when EIy = EIz and to the continuum model for circles (whose section rule is isotropic)."""
    from ..fe.section import Circle
    b = model.beams[0]
    sec = b.section
    iso = abs(sec.Iy - sec.Iz) <= 1e-12 * max(sec.Iy, sec.Iz) and abs(getattr(sec, "Iyz", 0.0)) <= 1e-12 * sec.Iy
    if b.element != "cubic" or not iso or (model.elastic == "continuum" and not isinstance(sec, Circle)):
        return Check("roll of the section: energy", float("nan"), RIGID_LIMIT, "skip",
                     "needs an isotropic section (structural: EIy = EIz; continuum: a circle) on the cubic element")
    m1 = one_element(model)
    q = _random_deformed(m1, rng)
    U = m1.strain_energy(q)
    worst = 0.0
    for angle in (0.3, 1.1, 2.0, -0.7, -2.6):
        e = m1.beams[0]
        rolled = Beam(e.name, e.s_nodes, _roll(e.reference.reshape(-1), angle), e.section, e.material)
        mr = Model([rolled], elastic=m1.elastic, poisson_remedy=m1.poisson_remedy,
                   shear_correction=m1.shear_correction, axial_points=m1.axial_points,
                   structural_terms=m1.structural_terms, structural_stiffness=m1.structural_stiffness)
        worst = max(worst, abs(mr.strain_energy(_roll(q, angle)) - U) / max(abs(U), 1e-300))
    return Check("roll of the section: energy", worst, RIGID_LIMIT, "pass" if worst <= RIGID_LIMIT else "fail",
                 "one deformed element, section axes rolled by 5 angles, relative energy change")


def _random_deformed(model: Model, rng: np.random.Generator) -> np.ndarray:
    """A large rigid motion of the reference plus random nodal perturbations: 1 % of the element
    length on positions, 0.03 on gradients (strains of a few per cent, no inverted section)."""
    parts = []
    for b in model.beams:
        h = b.length / b.elements
        scale = np.tile(np.repeat([0.01 * h] + [0.03] * (b.family.nvec - 1), 3), b.nodes)
        parts.append(scale * rng.normal(size=b.ndofs))
    size = max(b.length for b in model.beams)
    q = model_rigid_motion(model, model.reference_state(), large_rotation(rng), rng.normal(size=3) * size)
    return q + np.concatenate(parts)


def _coordinate_scale(model: Model) -> np.ndarray:
    """Typical size of each coordinate (element length for positions, 1 for gradients), for FD steps."""
    return np.concatenate([np.tile(np.repeat([b.length / b.elements] + [1.0] * (b.family.nvec - 1), 3), b.nodes)
                           for b in model.beams])


def check_tangent(model: Model, rng: np.random.Generator, columns: int = 48, step: float = 1e-6) -> Check:
    """The iteration matrix d2U/dq2 - dQ_ext/dq at a random deformed state against central finite
    differences of the residual dU/dq - Q_ext(q) (loads at factor 1), on ``columns`` random columns
    (all if fewer); reported as max |K_fd - K| / max |K| over those columns."""
    q = _random_deformed(model, rng)
    _, _, K = model.internal(q, 2)
    if model.has_moments:
        _, J = model.external_force(q, jacobian=True)
        K = K - J
    K = K.tocsc()
    cols = np.arange(model.n) if model.n <= columns else np.sort(rng.choice(model.n, columns, replace=False))
    h = step * _coordinate_scale(model)

    def residual(x: np.ndarray) -> np.ndarray:
        return model.internal(x, 1)[1] - model.external_force(x)

    worst, scale = 0.0, 0.0
    for j in cols:
        e = np.zeros(model.n)
        e[j] = h[j]
        fd = (residual(q + e) - residual(q - e)) / (2.0 * h[j])
        exact = K[:, j].toarray().ravel()
        worst = max(worst, float(np.max(np.abs(fd - exact))))
        scale = max(scale, float(np.max(np.abs(exact))))
    rel = worst / max(scale, 1e-300)
    return Check("tangent vs central differences", rel, TANGENT_LIMIT, "pass" if rel <= TANGENT_LIMIT else "fail",
                 f"{cols.size} of {model.n} columns at a random deformed state")


def run_checks(model: Model, seed: int = 0) -> list[Check]:
    """All self-checks on a model (only its elastic energy and loads are used; supports are ignored)."""
    rng = np.random.default_rng(seed)
    return [*check_rigid_motion(model, rng), check_element_eigenvalues(model), check_roll_invariance(model, rng),
            check_tangent(model, rng)]


def table(checks: list[Check]) -> str:
    """Printable table of the checks: name, value, limit, status and detail."""
    rows = [f"{'check':<34}  {'value':>10}  {'limit':>8}  {'':4}  detail",
            f"{'-' * 34}  {'-' * 10}  {'-' * 8}  ----  ------"]
    for c in checks:
        value = f"{c.value:10.2e}" if isinstance(c.value, float) else f"{c.value:10d}"
        limit = f"{c.limit:8.0e}" if isinstance(c.limit, float) else f"{c.limit:8d}"
        rows.append(f"{c.name:<34}  {value}  {limit}  {c.status:4}  {c.detail}")
    return "\n".join(rows)
