"""The assembled model: beams with their scikit-fem bases, the elastic energy, mass, loads and supports."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import skfem

from forms import cable as cable_forms
from forms.continuum import check_torsion, elasticity_sets, torsion_coefficients
from forms.mass import mass_blocks, section_inertia

from .energy import kernel, moment_kernel
from .fe.assembly import LinearSolver, Pattern, Reduction
from .energy.cable import CableEnergy
from .fe.constraints import Condensation, condense
from .energy.continuum_evaluator import ContinuumEvaluator
from .fe.element import NODAL_VECTORS, element_for, kron_eye3
from .fe.geometry import Beam
from .fe.loads import Gravity, LineLoad, Load, MOMENT_LOADS, PointForce, PointMoment
from .fe.quadrature import gauss_line
from .validate import finite_vector, integer_in

ELASTIC_MODELS = ("continuum", "structural")
#: (e_k x v)_c = v @ _CROSS[:, 3 c + k]: the cross products of the axes with a vector v (3,), _CROSS[j, 3 c + k] =
#: eps_ckj (Levi-Civita), for ``Model.rigid_modes``
_CROSS = np.cross(np.eye(3)[:, None], np.eye(3)[None]).transpose(1, 2, 0).reshape(3, 9)
#: the rotation a point moment works on, per elastic model (docs/elastic_models.md, "Point moments"): "section"
#: (the polar frame of r_y, r_z, ``fe.loads.SectionMoment``), "tangent" (bending on the tangent, torque on
#: the section: ``fe.loads.TangentMoment``; the cable's moments always work on its tangent);
#: ``forms.loads.point_moment`` (the spin of [r_x r_y r_z], Chrono's load) stays as the test oracle of the
#: former load
MOMENT_WORK = {"continuum": "section", "structural": "section", "structural-euler-bernoulli": "tangent"}


@dataclass
class Discretization:
    """What the model keeps per beam: offset of its coordinates, scikit-fem basis, element DOFs."""

    beam: Beam
    offset: int
    basis: skfem.CellBasis
    weights: np.ndarray
    element_dofs: np.ndarray            # (nel, 24) global indices ((nel, 42) for the quintic element)
    energy: object = None               # element energy evaluator (built on first use)
    reference: object = None            # continuum reference tensors (kernel.ReferenceTensors)


def _cable_mass(beam: Beam, translational: bool) -> np.ndarray:
    """The cable's element mass blocks rho A int S^T S dx in closed form (nel, 12, 12): per element rho A (Hermite
    mass, 4 x 4) x I3 (``forms.cable.hermite_masses``, all elements at once; the scikit-fem form ``forms.cable.mass``
    is its test oracle)."""
    rho_a = beam.material.rho * beam.section.area if translational else 0.0
    return kron_eye3(rho_a * cable_forms.hermite_masses(np.diff(beam.s_nodes)))


def _section_mass(d: Discretization, translational: bool, rotary: bool) -> np.ndarray:
    """The element mass blocks of a beam with a section (eq. 24), (nel, nd, nd): ``forms.mass.mass_blocks`` (the
    quadrature of the scikit-fem form ``forms.mass.mass``, its test oracle, as one contraction) x I3."""
    b, fam = d.beam, d.beam.family
    cols = fam.scalar_columns()
    m = section_inertia(d.basis.interpolate(b.reference_state()), b.section, b.material.rho)
    # scalar function s is basis function 3 s (its first component), its value in column cols[s]
    N = np.stack([np.asarray(d.basis.basis[3 * s][0])[0, c] for s, c in enumerate(cols)])
    return kron_eye3(mass_blocks(N, cols, m, d.basis.dx, translational, rotary))


class Model:
    """Beams, elastic model, supports and loads. Coordinates of all beams are stacked beam after beam,
    each node-major r, r_x, r_y, r_z (see ``ancf_fem.fe.element``).

    ``axial_points`` (Gauss points per element) and ``section_degree`` (exactness of the section rule)
    set the quadrature of the continuum energy; the defaults, 5 and 4, integrate the St. Venant-
    Kirchhoff energy of a straight beam exactly (a curved reference makes the integrand rational).

    ``torsion`` (continuum model): "saint-venant" (default) gives the twist of the linear section field the
    St. Venant stiffness G J of the section (eq. T1 of ``forms.continuum``); "section-field" keeps the bare
    continuum energy, whose warping-free section twists with about k G I_p (Chrono's ChElementBeamANCF_3243,
    26 G J for a 10:1 rectangle). The structural model has G J in eq. 27 and ignores the keyword."""

    def __init__(self, beams, elastic: str = "continuum", *, poisson_remedy: bool = True,
                 shear_correction: bool = True, axial_points: int = 5, section_degree: int = 4,
                 rotary_inertia: bool = True, torsion: str = "saint-venant",
                 structural_terms=None, structural_stiffness=None) -> None:
        beams = [beams] if isinstance(beams, Beam) else list(beams)
        if not beams:
            raise ValueError("beams must hold at least one Beam, got an empty list")
        for b in beams:
            if not isinstance(b, Beam):
                raise ValueError(f"beams must be ancf_fem.Beam objects, got {b!r}")
        names = [b.name for b in beams]
        if len(set(names)) != len(names):
            raise ValueError(f"beam names must be unique, got {names}")
        if elastic not in ELASTIC_MODELS:
            raise ValueError(f"elastic must be one of {ELASTIC_MODELS}, got {elastic!r}")
        # fewer than 3 Gauss points leave zero-energy modes in the element (a singular tangent)
        integer_in("axial_points", axial_points, 3, 20)
        integer_in("section_degree", section_degree, 0, 12)
        if elastic == "structural":
            # the family says which members the structural energy is derived for (Family.structural)
            other = [b.name for b in beams if not b.family.structural]
            if other:
                raise ValueError(f"elastic='structural' supports only the paper's element (order 3); beam(s) "
                                 f"{other} use the quintic element (order 5): use elastic='continuum' for them")
        self.torsion = check_torsion(torsion)
        self.beams = beams
        self.section_degree = int(section_degree)
        self.elastic = elastic
        self.poisson_remedy = bool(poisson_remedy)
        self.shear_correction = bool(shear_correction)
        self.rotary_inertia = bool(rotary_inertia)
        self.axial_points = int(axial_points)
        self.structural_terms = structural_terms
        self.structural_stiffness = structural_stiffness
        X, W = gauss_line(self.axial_points)
        self._disc: dict[str, Discretization] = {}
        offset = 0
        for b in beams:
            basis = skfem.CellBasis(b.mesh(), element_for(b.family), quadrature=(X[None, :], W), disable_doflocs=True)
            self._disc[b.name] = Discretization(b, offset, basis, W, basis.element_dofs.T + offset)
            offset += b.ndofs
        self.n = offset
        self._fixed: dict[int, tuple[float, float]] = {}
        self._linear: list[tuple[np.ndarray, np.ndarray, float]] = []
        self._loads: list[Load] = []       # the load items (fe.loads), in the order they were added
        self._masses: dict = {}            # mass matrices assembled so far, per (rotary, translational)
        self._mass_data: dict = {}         # ... and their data in the model's pattern
        self._f_dead = None
        self._pattern = None
        self._load_positions: dict = {}    # (load, elements) -> positions of its Jacobian blocks in pattern()
        self._condensation = None
        self._supported = False            # check_supported passed for the present supports
        self._reduction = None
        self._solver = None

    # ---- bookkeeping ------------------------------------------------------------------------
    def beam(self, beam) -> Beam:
        """The Beam object for a Beam or its name."""
        key = beam.name if isinstance(beam, Beam) else beam
        if key not in self._disc:
            raise ValueError(f"beam {key!r} is not part of this model (beams: {[b.name for b in self.beams]})")
        if isinstance(beam, Beam) and self._disc[key].beam is not beam:
            raise ValueError(f"beam {key!r}: this Beam object is not the one in the model (another beam with "
                             "the same name); pass the model's beam or its name")
        return self._disc[key].beam

    def offset(self, beam) -> int:
        return self._disc[self.beam(beam).name].offset

    # ---- read-only views for the layers built on the model (equations of motion, resultants, benchmarks) -----
    def discretization(self, beam) -> Discretization:
        """What the model keeps for one beam (basis, element DOFs, the evaluator once built)."""
        return self._disc[self.beam(beam).name]

    @property
    def discretizations(self) -> tuple[Discretization, ...]:
        """The per-beam discretizations, in the order of the beams (and of the global coordinates)."""
        return tuple(self._disc.values())

    def evaluator(self, beam):
        """The element energy evaluator of a beam (the interface ``ev(qe, order)``, ``section_forces``,
        ``stress_matrix``; built on first use)."""
        return self._energy(self.discretization(beam))

    @property
    def loads(self) -> tuple[Load, ...]:
        """The load items (``ancf_fem.fe.loads``: PointForce, SectionMoment/TangentMoment, LineLoad, Gravity per
        beam), in the order they were added."""
        return tuple(self._loads)

    @property
    def gravity_acceleration(self) -> np.ndarray | None:
        """The acceleration of gravity set by ``gravity`` (3,), or None."""
        return next((ld.acceleration for ld in self._loads if isinstance(ld, Gravity)), None)

    @property
    def line_loads(self) -> tuple[tuple[Beam, np.ndarray], ...]:
        """(beam, load per unit reference length (3,)) of every ``line_load`` call."""
        return tuple((ld.beam, ld.vector) for ld in self._loads if isinstance(ld, LineLoad))

    @property
    def point_loads(self) -> tuple[PointForce | PointMoment, ...]:
        """The point forces and moments (``force``, ``moment``: items with ``beam``, ``s``, ``vector``, ``y``, ``z``,
        ``moment``), in the order they were added."""
        return tuple(ld for ld in self._loads if isinstance(ld, (PointForce, PointMoment)))

    def beam_state(self, q: np.ndarray, beam) -> np.ndarray:
        """The coordinates (12 * nodes,) of one beam in a model state (21 per node for the quintic element)."""
        b = self.beam(beam)
        o = self.offset(b)
        return np.asarray(q)[o:o + b.ndofs]

    def dofs(self, beam, node, name: str = "node") -> dict[str, np.ndarray]:
        """Global indices of the nodal vectors r, r_x, r_y, r_z of a node (index, 'start', 'end' or arc length);
        for the quintic element also r_xx, r_yx, r_zx."""
        b = self.beam(beam)
        if isinstance(node, (int, np.integer)) and not isinstance(node, bool):
            if not 0 <= node < b.nodes:
                raise ValueError(f"{name} must lie in 0..{b.nodes - 1} for beam {b.name!r}, got {node!r}")
            i = int(node)
        else:
            i = b.node_at(node, name)
        base = self.offset(b) + b.family.per_node * i
        return {v: base + 3 * k + np.arange(3) for k, v in enumerate(b.family.nodal_vectors)}

    def reference_state(self) -> np.ndarray:
        """Reference nodal coordinates of all beams, (n,)."""
        return np.concatenate([b.reference_state() for b in self.beams])

    def check_state(self, q, name: str = "q") -> np.ndarray:
        """q as a float array of shape (n,), or ValueError naming ``name`` and the first bad coordinate."""
        return self._check_state(q, name)

    def linear_solver(self):
        """The factorization of the reduced matrices (banded LAPACK or SuperLU, chosen once by bandwidth)."""
        red = self.reduction()
        if self._solver is None or self._solver[0] is not red:
            self._solver = (red, LinearSolver(red.indptr, red.indices, red.nz))
        return self._solver[1]

    def _check_state(self, q, name: str = "q") -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise ValueError(f"{name} must have shape ({self.n},), got {q.shape}")
        if np.isfinite(q).all():
            return q
        bad = np.flatnonzero(~np.isfinite(q))
        if bad.size:
            raise ValueError(f"{name} must be finite: {name}[{bad[0]}] = {q[bad[0]]} ({self.describe_dof(bad[0])})")
        return q

    def describe_dof(self, i: int) -> str:
        """'beam NAME node N vector[c]' for a global coordinate index."""
        for d in self._disc.values():
            if d.offset <= i < d.offset + d.beam.ndofs:
                node, k = divmod(int(i) - d.offset, d.beam.family.per_node)
                return f"beam {d.beam.name!r} node {node} {d.beam.family.nodal_vectors[k // 3]}[{k % 3}]"
        return f"coordinate {i}"

    def rigid_modes(self, q=None) -> tuple[np.ndarray, list[str]]:
        """The 6 infinitesimal rigid-body modes of every beam about the reference (or about the state ``q``),
        (n, 6 * beams), and their names: translations along x, y, z and rotations about the axes through the
        origin."""
        q0 = self.reference_state() if q is None else self._check_state(q)
        R = np.zeros((self.n, 6 * len(self._disc)))
        names = []
        for j, d in enumerate(self._disc.values()):
            o, nd, fam = d.offset, d.beam.ndofs, d.beam.family
            # only r translates: the first vector of every node, component c along axis c
            rows = o + fam.per_node * np.arange(d.beam.nodes)[:, None] + np.arange(3)[None, :]
            R[rows, 6 * j + np.arange(3)[None, :]] = 1.0
            # every nodal vector v turns: e_k x v, one product with the Levi-Civita symbol for all of them
            R[o:o + nd, 6 * j + 3:6 * j + 6] = (q0[o:o + nd].reshape(-1, 3) @ _CROSS).reshape(nd, 3)
            names += [f"translation along {a} of beam {d.beam.name!r}" for a in "xyz"]
            names += [f"rotation about {a} of beam {d.beam.name!r}" for a in "xyz"]
        return R, names

    def _constraint_rows(self, R: np.ndarray) -> np.ndarray:
        """The supports and linear constraints applied to the columns of R (motions (n, k)): (rows, k)."""
        rows = [R[sorted(self._fixed)]] if self._fixed else []
        for idx, coef, _ in self._linear:
            rows.append((coef @ R[idx])[None, :])
        return np.vstack(rows) if rows else np.zeros((0, R.shape[1]))

    def spin_modes(self, q) -> np.ndarray:
        """The infinitesimal rigid motions about the state q that the supports and constraints leave free,
        (n, k) with orthonormal columns (k = 0 for a supported model whose beams all have a section). On a
        supported model these are the spins of cables: a clamp holds a cable's r and the direction of r_x, so
        the turn of the whole cable about the clamped tangent is free; on the straight reference it moves no
        coordinate (``free_rigid_modes`` leaves it out), but on a cable curved off that axis it moves every
        node out of the plane of bending, and no energy of the cable resists it (no torsion). It is the
        torsion the cable leaves out, not a deformation of the rod (``critical.PathMonitor`` excludes it)."""
        if all(b.family.has_section for b in self.beams):
            return np.zeros((self.n, 0))
        R, _ = self.rigid_modes(q)
        scale = float(np.linalg.norm(R, axis=0).max())          # a unit translation of every node
        A = self._constraint_rows(R)
        if A.shape[0]:
            _, sv, Vt = np.linalg.svd(A)
            rank = int((sv > 1e-9 * max(float(sv.max()) if sv.size else 1.0, 1e-300)).sum())
            R = R @ Vt[rank:].T
        if R.shape[1] == 0:
            return R
        U, s, _ = np.linalg.svd(R, full_matrices=False)
        # on the straight reference the spin is the zero vector (to round-off): no motion
        return U[:, s > 1e-9 * scale]

    def _held_by_a_node(self) -> bool:
        """True when every beam has a node whose supports alone remove all its rigid motions that move a
        coordinate (then no free mode exists and ``free_rigid_modes`` need not decompose anything); False when
        this test does not decide (the full test then does).

        An infinitesimal rigid motion of a beam moves the position of a node by u + w x r and each of its other
        nodal vectors v (gradients, their derivatives) by w x v. At a node whose r is fixed, u = -w x r:
        the motion is w alone. Fixed vectors v give w x v = 0. Two fixed vectors a, b that are not parallel
        give w = 0 (w x a = 0 puts w along a, then w x b = 0 puts it along b): the structural and continuum
        clamp (r, r_y, r_z), ``fix_all``. A cable node has r and r_x only; with r fixed and r_x held in the
        two directions c1, c2 that complete t = r_x to a basis (the cable clamp: two linear constraints, or two
        fixed components for a tangent along an axis; or r_x fixed), c_k . (w x t)
        = 0 and t . (w x t) = 0 give w x t = 0: w = a t, the spin about the clamped tangent. It moves r_i of
        every node by a t x (r_i - r_c) and every r_x,i by a t x r_x,i: nothing on a straight cable along t
        (the spin ``free_rigid_modes`` leaves out), so the beam is held; a cable bent off t is left to the
        full test, which names the spin. Other constraints only remove motions, and each beam's motions are its
        own, so a model all of whose beams are held is supported.
        The tolerances only decide when to trust this test: vectors at an angle of at least 1e-3 rad, and a
        cable straight to 1e-12 of its size (straighter than the full test resolves); else False."""
        fixed, q0 = self._fixed, None
        if not fixed:
            return False
        held_rx = {}      # linear constraints on three indices (a cable clamp's r_x): their directions
        for idx, c, _ in self._linear:
            if idx.size == 3:
                held_rx.setdefault(tuple(idx.tolist()), []).append(c.tolist())
        for d in self._disc.values():
            fam, o, pn = d.beam.family, d.offset, d.beam.family.per_node
            nodes = sorted({(i - o) // pn for i in fixed if o <= i < o + d.beam.ndofs and (i - o) % pn < 3})
            ok = False
            for k in nodes:
                base = o + pn * k
                if not (base in fixed and base + 1 in fixed and base + 2 in fixed):
                    continue
                if q0 is None:
                    q0 = self.reference_state()
                # the 3-vectors on Python floats: a few products, cheaper than numpy's calls on them
                vecs = [q0[base + 3 * j:base + 3 * j + 3].tolist() for j in range(1, fam.nvec)
                        if base + 3 * j in fixed and base + 3 * j + 1 in fixed and base + 3 * j + 2 in fixed]
                if fam.has_section:
                    ok = any(math.sqrt(_dot(ab := _cross3(a, b), ab)) >= 1e-3 * math.sqrt(_dot(a, a) * _dot(b, b))
                             for i, a in enumerate(vecs) for b in vecs[i + 1:])
                else:
                    t = q0[base + 3:base + 6].tolist()
                    dirs = held_rx.get((base + 3, base + 4, base + 5), []) + [
                        [float(a == c) for a in range(3)] for c in range(3) if base + 3 + c in fixed]
                    holds = bool(vecs) or any(
                        abs(_dot(_cross3(c1, c2), t)) >= 1e-3 * math.sqrt(_dot(c1, c1) * _dot(c2, c2) * _dot(t, t))
                        for i, c1 in enumerate(dirs) for c2 in dirs[i + 1:])
                    if holds:
                        # straight along t: every r_i - r_c and r_x,i without a part across t
                        v = q0[o:o + d.beam.ndofs].reshape(-1, 2, 3)
                        rel = np.concatenate([v[:, 0] - q0[base:base + 3], v[:, 1]])
                        tn = np.asarray(t) / math.sqrt(_dot(t, t))
                        across = rel - np.outer(rel @ tn, tn)
                        ok = float(np.abs(across).max()) <= 1e-12 * float(np.abs(rel).max())
                if ok:
                    break
            if not ok:
                return False
        return True

    def free_rigid_modes(self) -> list[str]:
        """Rigid-body motions that the supports and constraints leave free (an unsupported static model
        is singular): empty for a supported model, else one description per free mode. Where a node of
        every beam holds it (``_held_by_a_node``, decided from the supports alone) there is none, without the
        singular value decompositions."""
        if self._held_by_a_node():
            return []
        return self._free_rigid_modes_decomposed()

    def _free_rigid_modes_decomposed(self) -> list[str]:
        """``free_rigid_modes`` by the singular value decompositions of the constraint rows on the rigid modes."""
        R, names = self.rigid_modes()
        # a straight cable's spin about its own axis moves no coordinate: not a motion to support
        scale = np.linalg.norm(R, axis=0)
        moves = scale > 1e-12 * max(float(np.abs(R).max()), 1e-300)
        if not moves.all():
            R, names, scale = R[:, moves], [nm for nm, k in zip(names, moves) if k], scale[moves]
        A = self._constraint_rows(R) / scale
        _, sv, Vt = np.linalg.svd(A) if A.shape[0] else (None, np.zeros(0), np.eye(R.shape[1]))
        rank = int((sv > 1e-9 * max(float(sv.max()) if sv.size else 1.0, 1e-300)).sum())
        free = Vt[rank:]
        if free.shape[0] and any(not b.family.has_section for b in self.beams):
            # ... nor does a combination that amounts to that spin (a cable off the origin's axes)
            _, s2, V2 = np.linalg.svd((R / scale) @ free.T, full_matrices=False)
            # (on unit columns: relative to s2.max() alone the spin's round-off would pass as a motion)
            free = V2[s2 > 1e-9 * max(float(s2.max()), 1.0)] @ free
        out = []
        for v in free:
            big = np.argsort(-np.abs(v))
            main = [j for j in big if abs(v[j]) > 0.1 * abs(v[big[0]])]
            out.append(names[main[0]] if len(main) == 1 else
                       " ".join(f"{v[j] / v[main[0]]:+.2g} x {names[j]}" for j in main))
        return out

    def check_supported(self) -> None:
        """Raise ValueError naming the free rigid-body modes of an unsupported model (before any solve). Checked
        once for a set of supports (a support or constraint added checks again)."""
        if self._supported:
            return
        free = self.free_rigid_modes()
        if free:
            raise ValueError(f"the model is not supported: {len(free)} free rigid-body mode(s) make the static "
                             f"system singular: {'; '.join(free)}. Add supports (clamp, pin, prescribe) or joints.")
        self._supported = True

    # ---- elastic energy ---------------------------------------------------------------------
    def _energy(self, d: Discretization):
        if d.energy is None:
            b = d.beam
            q0 = b.reference_state()
            if not b.family.has_section:
                # the cable carries axial strain and bending only, whichever energy the beams with a section use
                d.energy = CableEnergy(b, *gauss_line(self.axial_points))
            elif self.elastic == "continuum":
                sets = elasticity_sets(b.material, b.section, self.poisson_remedy, self.shear_correction)
                grads = () if self.torsion != "saint-venant" else (kernel.build_gradient_set(
                    d.basis, q0, torsion_coefficients(b.material, b.section, self.shear_correction,
                                                      self.section_degree), d.weights),)
                kinds = kernel.element_kinds(*kernel.reference_key(d.basis, q0, b.family.positions))
                ref = kernel.reference_tensors(kernel.build_point_sets(d.basis, q0, b.section, sets, d.weights,
                                                                          self.section_degree), gradient_sets=grads,
                                               kinds=kinds)
                ref.positions = b.family.positions
                ref.Q0 = kernel.local_coordinates(q0[d.basis.element_dofs.T], b.family.positions)
                d.reference = ref
                d.energy = ContinuumEvaluator(ref, b, sets, self.section_degree,
                                              torsion_coefficients=grads[0].A if grads else None)
            else:
                from .energy.structural import structural_evaluator
                d.energy = structural_evaluator(d.basis, q0, b, self.structural_stiffness, self.structural_terms,
                                                self.shear_correction)
        return d.energy

    def pattern(self) -> Pattern:
        """The sparsity pattern and scatter map of the element blocks (built once; ``ancf_fem.fe.assembly``)."""
        if self._pattern is None:
            self._pattern = Pattern([d.element_dofs for d in self._disc.values()], self.n)
        return self._pattern

    def reduction(self) -> Reduction:
        """The model's condensation applied to the pattern: T^T A T as data (built once per set of supports)."""
        cond = self.condensation()
        if self._reduction is None or self._reduction[0] is not cond:
            self._reduction = (cond, Reduction(self.pattern(), None if cond.selection else cond.T, cond.free))
        return self._reduction[1]

    def internal_data(self, q, order: int = 2):
        """U, dU/dq (n,) and the Hessian as CSR data on ``pattern()`` (no matrix object built)."""
        q = self._check_state(q)
        U = 0.0
        R, Ks = [], []
        for d in self._disc.values():
            Ue, Re, Ke = self._energy(d)(q[d.element_dofs], order)
            U += float(Ue.sum())
            if order >= 1:
                R.append(Re)
            if order >= 2:
                Ks.append(Ke)
        pattern = self.pattern()
        return U, (pattern.vector(R) if order >= 1 else None), (pattern.data(Ks) if order >= 2 else None)

    def internal(self, q, order: int = 2):
        """Strain energy U, its gradient dU/dq (n,) and Hessian (scipy.sparse CSR) at state q."""
        U, R, data = self.internal_data(q, order)
        return U, R, (self.pattern().csr(data) if data is not None else None)

    def mixed_data(self, q, dq, base=None):
        """U, dU/dq (n,) and the mixed-integration-point tangent as pattern data at q after the Newton increment dq
        (Magisano, Leonetti & Garcea 2017, CMAME 313:986), or None where a beam's energy has none (then the
        caller uses the plain tangent).

        Newton on the mixed form (displacements and the stresses at the integration points as independent
        unknowns, the stresses condensed point by point) has the right-hand side of the displacement method but
        the geometric stiffness of the stress of the *linearized* strain of the last increment, sigma_lin =
        C (E(q - dq) + dE(q - dq)[dq]), not of the stress C E(q) of the strain reached. A rotation increment, whose
        linearized strain is zero and whose exact strain is the spurious stretch that makes the displacement
        iterations zig-zag through axial residuals, then carries no axial stress into the next tangent.

        Continuum energy: the Green strain is quadratic in q, E(q) = E(q - dq) + dE[dq] + E2(dq) with E2(dq) =
        dE_dq[dq] / 2, so the change of the tangent is -1/2 of the initial-stress matrix of dq's linearized strain
        about dq itself (``kernel.stress_matrix(dq, dq)``), for any base state. Structural and cable energies (sums of
        1/2 k eps(q)^2 over strain measures): the evaluator's ``mixed(qe, dqe)``, exact for them. An evaluator
        without ``mixed`` gives None (the plain tangent).

        ``base``: the state q_p whose linearized strain the stresses extrapolate by dq (default q - dq); a predicted
        start differs from it (``ancf_fem.solvers.predictor``). Continuum: with D = q - q_p, sigma_lin - C E(q) =
        C (dE(q_p)[dq - D] - E2(D)), i.e. the change S(q_p, dq - D) - S(D, D) / 2."""
        q = self._check_state(q)
        dq = np.asarray(dq, dtype=float)
        qp = None if base is None else self._check_state(base, "base")
        U = 0.0
        R, Ks = [], []
        for d in self._disc.values():
            ev = self._energy(d)
            qe, de = q[d.element_dofs], dq[d.element_dofs]
            pe = None if qp is None else qp[d.element_dofs]
            if d.beam.family.has_section and self.elastic == "continuum":
                Ue, Re, Ke = ev(qe, 2)
                D = de if pe is None else qe - pe
                Ke = Ke - 0.5 * kernel.stress_matrix(D, D, self.reference_tensors(d.beam))
                if pe is not None:
                    Ke = Ke + ev.stress_matrix(pe, de - D)
            elif hasattr(ev, "mixed"):
                Ue, Re, Ke = ev.mixed(qe, de) if pe is None else ev.mixed(qe, de, pe)
            else:
                return None
            U += float(Ue.sum())
            R.append(Re)
            Ks.append(Ke)
        pattern = self.pattern()
        return U, pattern.vector(R), pattern.data(Ks)

    def reference_tensors(self, beam) -> kernel.ReferenceTensors:
        """The continuum kernel's reference tensors of a beam (built on first use, then kept)."""
        if self.elastic != "continuum":
            raise ValueError(f"reference tensors belong to the continuum energy, the model has elastic={self.elastic!r}")
        d = self._disc[self.beam(beam).name]
        self._energy(d)
        return d.reference

    def stress_stiffness(self, q, u) -> sp.csr_matrix:
        """Initial-stress matrix of the stress carried by the linearized strain of the increment u at q: the
        classical geometric matrix of linear buckling (REMEDIES.md section 3), from each beam's evaluator
        (``ev.stress_matrix``), for every elastic model."""
        q, u = self._check_state(q), self._check_state(u)
        Ks = [self._energy(d).stress_matrix(q[d.element_dofs], u[d.element_dofs])
              for d in self._disc.values()]
        return self.pattern().matrix(Ks)

    def strain_energy(self, q) -> float:
        return self.internal(q, 0)[0]

    def elastic_force(self, q) -> np.ndarray:
        """Generalized elastic force Q = -dU/dq (paper eq. 37)."""
        return -self.internal(q, 1)[1]

    def tangent_stiffness(self, q) -> sp.csr_matrix:
        """d2U/dq2 at state q (the elastic part of the iteration matrix)."""
        return self.internal(q, 2)[2]

    # ---- mass -------------------------------------------------------------------------------
    def mass_matrix(self, rotary: bool | None = None, translational: bool = True) -> sp.csr_matrix:
        """Constant mass matrix M = int rho S^T S dV (eq. 24), assembled by scikit-fem once per
        combination of the eq. 26 terms. ``rotary`` None follows the model's ``rotary_inertia`` switch."""
        key = (self.rotary_inertia if rotary is None else bool(rotary), bool(translational))
        if key not in self._masses:
            self._masses[key] = self.pattern().csr(self.mass_data(*key))
        return self._masses[key]

    def mass_data(self, rotary: bool | None = None, translational: bool = True) -> np.ndarray:
        """The mass matrix's data in the model's pattern (``pattern().csr(mass_data(...))`` is ``mass_matrix``), for
        who reduces it through the pattern without the sparse matrix (a dense modal analysis)."""
        key = (self.rotary_inertia if rotary is None else bool(rotary), bool(translational))
        if key not in self._mass_data:
            # the element blocks of all beams scattered once through the model's pattern (the stiffness's: a
            # modal analysis then takes both matrices' data in the same order)
            blocks = [_section_mass(d, key[1], key[0]) if d.beam.family.has_section
                      else _cable_mass(d.beam, key[1])     # the cable: centre-line inertia only (no rotary inertia)
                      for d in self._disc.values()]
            self._mass_data[key] = self.pattern().data(blocks)
        return self._mass_data[key]

    # ---- supports ---------------------------------------------------------------------------
    def _fix(self, idx: np.ndarray, values: np.ndarray | None = None) -> None:
        q0 = self.reference_state()
        vals = q0[idx] if values is None else values
        for i, v in zip(idx, vals):
            self._fixed[int(i)] = (float(q0[i]), float(v))
        self._condensation = None
        self._supported = False

    def clamp(self, beam, where="start") -> None:
        """Clamp a node: r, r_y and r_z fixed at their reference values; r_x stays free so that axial
        strain and shear at the root are not suppressed (continuum model, structural Timoshenko model). In
        the structural model's Euler-Bernoulli variant (structural terms with shear off) the direction of
        r_x is held too (its length stays free): there the centre line carries the bending alone.
        The quintic element needs nothing more: r, r_y, r_z remove the six rigid motions, and r_xx, r_yx,
        r_zx (root curvature, twist rate and section stretch rates) are free at a clamped root.
        The cable (no section vectors) is clamped by r and the direction of r_x (two linear constraints
        perpendicular to the reference axis, which the condensation makes a selection where that axis is a global
        one; its length, the root's axial strain, stays free)."""
        d = self.dofs(beam, where, "where")
        if not self.beam(beam).family.has_section:
            q0 = self.reference_state()
            self._fix(d["r"])
            t = q0[d["r_x"]] / np.linalg.norm(q0[d["r_x"]])
            p = np.eye(3)[int(np.argmin(np.abs(t)))]
            n = np.cross(t, p)
            n /= np.linalg.norm(n)
            for v in (n, np.cross(t, n)):
                # along a global axis a constraint with one unit coefficient: the condensation makes it a selection
                self.constrain(d["r_x"], v, float(v @ q0[d["r_x"]]))
            return
        self._fix(np.concatenate([d["r"], d["r_y"], d["r_z"]]))
        if self.euler_bernoulli:
            # Euler-Bernoulli variant: the section is tied to the tangent only through the nodal shear
            # tie, so a clamp must also hold the direction of r_x (no root shear in that theory)
            q0 = self.reference_state()
            ry, rz = q0[d["r_y"]], q0[d["r_z"]]
            n = ry / np.linalg.norm(ry)
            b = rz - (rz @ n) * n
            for v in (n, b / np.linalg.norm(b)):
                self.constrain(d["r_x"], v, float(v @ q0[d["r_x"]]))

    def fix_all(self, beam, where="start") -> None:
        """Fix all 12 coordinates of a node (also r_x: over-constrains axial strain at the root); all 21
        of a quintic node, all 6 (r, r_x) of a cable node."""
        d = self.dofs(beam, where, "where")
        self._fix(np.concatenate(list(d.values())))

    def pin(self, beam, where="start") -> None:
        """Pin a node: position fixed, gradients free."""
        self._fix(self.dofs(beam, where, "where")["r"])

    def prescribe(self, beam, where, vector: str, value) -> None:
        """Prescribe nodal vector ``vector`` ('r', 'r_x', 'r_y', 'r_z'; quintic also 'r_xx', 'r_yx', 'r_zx'; the
        cable only 'r', 'r_x') of a node; static solves ramp it from its reference value with the load factor."""
        names = self.beam(beam).family.nodal_vectors
        if vector not in names:
            raise ValueError(f"vector must be one of {names}, got {vector!r}")
        self._fix(self.dofs(beam, where, "where")[vector], finite_vector("value", value))

    def constrain(self, indices, coefficients, rhs: float = 0.0) -> None:
        """General linear constraint sum_k coefficients[k] * q[indices[k]] = rhs."""
        idx = np.asarray(indices, dtype=int).reshape(-1)
        c = np.asarray(coefficients, dtype=float).reshape(-1)
        if idx.size != c.size or idx.size == 0:
            raise ValueError(f"indices and coefficients must be non-empty and of equal length, got {idx.size} and {c.size}")
        if np.any(idx < 0) or np.any(idx >= self.n):
            raise ValueError(f"indices must lie in 0..{self.n - 1}, got {idx.tolist()}")
        if not (np.all(np.isfinite(c)) and math.isfinite(float(rhs))):
            raise ValueError(f"coefficients and rhs must be finite, got {c.tolist()}, {rhs!r}")
        self._linear.append((idx, c, float(rhs)))
        self._condensation = None
        self._supported = False

    def connect(self, beam_a, where_a, beam_b, where_b, vectors=NODAL_VECTORS) -> None:
        """Connect two nodes whose reference positions coincide. With all four vectors: a rigid joint;
        where the reference frames differ (beams meeting at an angle) the gradients are tied by
        F_b = F_a C, F = [r_x | r_y | r_z], C = F_a0^-1 F_b0, which keeps the reference angle (the
        slope-discontinuity joint of Shabana & Mikkola 2003). ``vectors=('r',)`` is a spherical joint;
        a subset of equal gradients ties just those. Quintic beams (order 5) are tied through the same four
        vectors: r_xx, r_yx, r_zx stay independent on both sides (the joint transmits r, r_x and the section,
        not the curvature), so quintic and cubic beams can be joined."""
        da, db = self.dofs(beam_a, where_a, "where_a"), self.dofs(beam_b, where_b, "where_b")
        vectors = tuple(vectors)
        sectionless = [n for n in (beam_a, beam_b) if not self.beam(n).family.has_section]
        if sectionless:
            # a cable node has r and r_x only: it joins through those (r alone: a spherical joint)
            if vectors == NODAL_VECTORS:
                vectors = ("r", "r_x")
            if not set(vectors) <= {"r", "r_x"}:
                raise ValueError(f"vectors = {vectors!r}: a cable node has only r and r_x to connect")
        for v in vectors:
            if v not in NODAL_VECTORS:
                raise ValueError(f"vectors must be a subset of {NODAL_VECTORS}, got {vectors!r}")
        q0 = self.reference_state()
        size = max(b.length for b in self.beams)
        if "r" in vectors and np.linalg.norm(q0[da["r"]] - q0[db["r"]]) > 1e-9 * size:
            raise ValueError(f"where_b = {where_b!r}: the node at {q0[db['r']].round(9).tolist()} does not coincide "
                             f"with the node at {q0[da['r']].round(9).tolist()}")
        gradients = [v for v in vectors if v != "r"]
        differ = [v for v in gradients if np.linalg.norm(q0[da[v]] - q0[db[v]]) > 1e-9]
        if differ and set(gradients) != {"r_x", "r_y", "r_z"}:
            raise ValueError(f"vectors = {vectors!r}: {', '.join(differ)} differ between the two beams in the "
                             "reference; join all of r_x, r_y, r_z (a rigid joint at an angle) or only r")
        for v in (vectors if not differ else [v for v in vectors if v == "r"]):
            for i, j in zip(da[v], db[v]):
                self.constrain([i, j], [1.0, -1.0], 0.0)
        if differ:
            Fa = np.column_stack([q0[da[v]] for v in ("r_x", "r_y", "r_z")])
            Fb = np.column_stack([q0[db[v]] for v in ("r_x", "r_y", "r_z")])
            C = np.linalg.solve(Fa, Fb)
            for j, vb in enumerate(("r_x", "r_y", "r_z")):
                for c in range(3):
                    idx = [db[vb][c]] + [da[va][c] for va in ("r_x", "r_y", "r_z")]
                    self.constrain(idx, [1.0, -C[0, j], -C[1, j], -C[2, j]], 0.0)

    @property
    def mass_assembled(self) -> bool:
        """Whether any mass matrix was assembled (a static analysis never needs one)."""
        return bool(self._masses or self._mass_data)

    def condensation(self) -> Condensation:
        if self._condensation is None:
            self._condensation = condense(self.n, self._fixed, self._linear)
        return self._condensation

    # ---- loads ------------------------------------------------------------------------------
    def _add_load(self, load: Load) -> None:
        self._loads.append(load)
        if not load.depends_on_state:
            self._f_dead = None

    def force(self, beam, where, F, y: float = 0.0, z: float = 0.0) -> None:
        """Dead force F (global axes) at the material point (s, y, z) of a beam (s: 'start', 'end', number)."""
        b = self.beam(beam)
        s = b.arc_length(where, "where")
        y, z = float(y), float(z)
        if not (math.isfinite(y) and math.isfinite(z)):
            raise ValueError(f"y and z must be finite, got y={y!r}, z={z!r}")
        if (y or z) and not b.family.has_section:
            raise ValueError(f"beam {b.name!r} is a cable (no section): a force acts on its centre line only, "
                             f"got y={y!r}, z={z!r}")
        self._add_load(PointForce(self._disc[b.name], s, finite_vector("F", F), y, z))

    def moment(self, beam, where, M) -> None:
        """Dead moment M in global axes at a centre-line point; its generalized force acts through the
        current section gradients and carries a load stiffness. Which rotation it works on (``MOMENT_WORK``,
        docs/elastic_models.md): the polar section frame of (r_y, r_z) in the continuum and the Timoshenko
        structural model, the tangent (bending) and the section (torque) in the Euler-Bernoulli variant, the
        tangent on the cable."""
        b = self.beam(beam)
        s = b.arc_length(where, "where")
        key = "structural-euler-bernoulli" if self.euler_bernoulli else self.elastic
        work = MOMENT_WORK[key] if b.family.has_section else "tangent"
        M = finite_vector("M", M)
        # the compiled closed form of the reference work (energy.moment_kernel)
        kernel_work = {"section": moment_kernel.section_moment, "tangent": moment_kernel.tangent_moment}[work]
        self._add_load(MOMENT_LOADS[work](self._disc[b.name], s, M, work=kernel_work))

    def gravity(self, g) -> None:
        """Gravity acceleration g (global axes) acting on all beams as a body force (a second call replaces it)."""
        g = finite_vector("g", g)
        self._loads = [ld for ld in self._loads if not isinstance(ld, Gravity)]
        for d in self._disc.values():
            self._add_load(Gravity(d, g))
        self._f_dead = None

    def line_load(self, beam, q) -> None:
        """Distributed dead load q (force per reference length) on the centre line of a beam."""
        b = self.beam(beam)
        self._add_load(LineLoad(self._disc[b.name], finite_vector("q", q)))

    @property
    def has_moments(self) -> bool:
        """Whether a load depends on the state (the point moments): then ``external_force`` has a Jacobian."""
        return any(ld.depends_on_state for ld in self._loads)

    def dead_load(self) -> np.ndarray:
        """The state-independent generalized external force (n,), summed once over the dead load items."""
        if self._f_dead is None:
            f = np.zeros(self.n)
            for ld in self._loads:
                if not ld.depends_on_state:
                    ld.add_force(f)
            self._f_dead = f
        return self._f_dead

    def gravity_force(self) -> np.ndarray:
        """The gravity part of the dead load (n,): int rho S^T g dV (zero without gravity)."""
        f = np.zeros(self.n)
        for ld in self._loads:
            if isinstance(ld, Gravity):
                ld.add_force(f)
        return f

    def external_force(self, q, jacobian: bool = False):
        """Generalized external force Q_ext(q) (n,): the dead loads' sum plus the state-dependent loads (point
        moments) at q; and, if asked, dQ_ext/dq (sparse CSR: on ``pattern()`` with the state-dependent loads'
        Jacobians, ``external_data``; empty without them)."""
        if jacobian:
            f, data = self.external_data(q)
            return f, (self.pattern().csr(data) if data is not None else sp.csr_matrix((self.n, self.n)))
        f = self.dead_load().copy()
        for ld in self._loads:
            if ld.depends_on_state:
                ld.add_force(f, q)
        return f

    def external_data(self, q) -> tuple[np.ndarray, np.ndarray | None]:
        """Q_ext(q) (n,) and dQ_ext/dq as data on ``pattern()``, or None without state-dependent loads: what
        ``external_force(q, jacobian=True)`` gives, without a sparse matrix per call (a state-dependent load acts
        on element blocks, so its Jacobian lies on the element pattern; the positions are found once per load)."""
        f = self.dead_load().copy()
        live = [ld for ld in self._loads if ld.depends_on_state]
        if not live:
            return f, None
        pattern = self.pattern()
        data = np.zeros(pattern.nnz)
        for ld in live:
            e, F, J = ld.force_and_jacobian(q)
            dofs = ld.disc.element_dofs[e]
            np.add.at(f, dofs, F)
            key = (id(ld), e.tobytes())
            pos = self._load_positions.get(key)
            if pos is None:
                pos = self._load_positions[key] = pattern.positions(
                    np.broadcast_to(dofs[:, :, None], J.shape).ravel(),
                    np.broadcast_to(dofs[:, None, :], J.shape).ravel())
            np.add.at(data, pos, J.ravel())          # one element block: no array of the pattern's size per load
        return f, data

    @property
    def euler_bernoulli(self) -> bool:
        """True for the structural model with shear switched off (its Euler-Bernoulli variant)."""
        return self.elastic == "structural" and self.structural_terms is not None and not self.structural_terms.shear

    # ---- results ----------------------------------------------------------------------------
    def position(self, q, beam, where, y: float = 0.0, z: float = 0.0) -> np.ndarray:
        """Position (3,) of material point (s, y, z) of a beam in state q."""
        b = self.beam(beam)
        s = b.arc_length(where, "where")
        f = b.field(self.beam_state(q, b), [s])
        return f["r"][0] + y * f["r_y"][0] + z * f["r_z"][0]

    def require_cubic(self, what: str) -> None:
        """Raise ValueError if a beam uses another element where ``what`` supports only the paper's element."""
        other = [b for b in self.beams if b.element != "cubic"]
        if other:
            names = ", ".join(f"{b.name!r} ({b.element})" for b in other)
            raise ValueError(f"{what} supports only the paper's element (order 3); beam(s) {names} use another "
                             "member of the element family (the quintic element, order 5, or the cable): use static, "
                             "modal or mass-matrix analyses, or the Newmark-family and explicit integrators for them")

    def __repr__(self) -> str:
        return f"Model({len(self.beams)} beams, n={self.n}, elastic={self.elastic!r})"


def _dot(a: list, b: list) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross3(a: list, b: list) -> list:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
