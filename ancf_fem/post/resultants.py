"""Section forces along a beam from the energy that ran: N, Q2, Q3, T, M2, M3 on the current section triad
(t_s, n_s, b_s), from each element evaluator's ``section_forces`` (``ancf_fem.energy.continuum_evaluator`` for
the continuum model, the structural and cable evaluators for theirs).

Sign convention: the force and moment that the part of the beam at larger s exerts on the part at smaller s,
the moment about the current centre-line point. So N > 0 is tension, and at a cut of a structure in
equilibrium (f, m) equal the loads on the part beyond the cut, sum F_k and sum (x_k - r(s)) x F_k + M_k.
Q2, M2 act along / about n_s (the section y axis), Q3, M3 along / about b_s (z), T about t_s.

Units are those of the model's input: force and force x length (``UNITS``); a scene with a declared unit
system names them (``unit_names``)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .units import unit_names

#: the six resultants in the order of the evaluator interface
NAMES = ("N", "Q2", "Q3", "T", "M2", "M3")
UNITS = {"s": "length", "N": "force", "Q2": "force", "Q3": "force", "T": "force*length",
         "M2": "force*length", "M3": "force*length", "force": "force", "moment": "force*length"}


@dataclass
class SectionForces:
    """Resultants of one beam at reference arc lengths ``s`` (m,): N, Q2, Q3, T, M2, M3 (m,) each, the
    section triad ``frame`` (m, 3, 3) (columns t_s, n_s, b_s in global axes) and the same force and moment
    as global vectors ``force``, ``moment`` (m, 3). ``units`` names the unit of every array."""

    beam: str
    s: np.ndarray
    N: np.ndarray
    Q2: np.ndarray
    Q3: np.ndarray
    T: np.ndarray
    M2: np.ndarray
    M3: np.ndarray
    frame: np.ndarray
    elastic: str = ""

    @property
    def units(self) -> dict[str, str]:
        return dict(UNITS)

    @property
    def values(self) -> np.ndarray:
        """(m, 6) in the order N, Q2, Q3, T, M2, M3."""
        return np.stack([getattr(self, k) for k in NAMES], axis=-1)

    @property
    def force(self) -> np.ndarray:
        return np.einsum("mij,mj->mi", self.frame, self.values[:, :3])

    @property
    def moment(self) -> np.ndarray:
        return np.einsum("mij,mj->mi", self.frame, self.values[:, 3:])

    @property
    def shear_force(self) -> np.ndarray:
        """|Q| = sqrt(Q2^2 + Q3^2)."""
        return np.hypot(self.Q2, self.Q3)

    @property
    def bending_moment(self) -> np.ndarray:
        """|M_b| = sqrt(M2^2 + M3^2)."""
        return np.hypot(self.M2, self.M3)

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in NAMES + ("s", "force", "moment"):
            raise KeyError(f"section forces hold {NAMES + ('s', 'force', 'moment')}, not {name!r}")
        return getattr(self, name)

    def as_dict(self) -> dict:
        """Plain arrays by name (result.json)."""
        return {"s": self.s, **{k: getattr(self, k) for k in NAMES}, "units": self.units}


def evaluator_section_forces(model, beam, qe: np.ndarray, xi) -> tuple[np.ndarray, np.ndarray]:
    """The beam's evaluator's ``section_forces(qe, xi)``; NotImplementedError naming the model if it has none."""
    d = model.discretization(beam)
    ev = model.evaluator(d.beam)
    fn = getattr(ev, "section_forces", None)
    if fn is None:
        raise NotImplementedError(f"section forces: the element evaluator of elastic model {model.elastic!r} "
                                  f"(beam {d.beam.name!r}) has no section_forces")
    return fn(qe, xi)


def default_stations(beam, per_element: int = 2) -> np.ndarray:
    """Default arc lengths: the nodes and ``per_element - 1`` equally spaced points inside each element."""
    s = beam.s_nodes
    inner = (s[:-1, None] + np.outer(np.diff(s), np.arange(per_element) / per_element)).ravel()
    return np.append(inner, s[-1])


METHODS = ("stress", "nodal")


def section_forces(model, q: np.ndarray, beam, s=None, method: str = "stress",
                   load_factor: float = 1.0) -> SectionForces:
    """Section forces of a beam in state q.

    ``method`` "stress" (constitutive): the element evaluator's ``section_forces`` at reference arc lengths
    ``s`` ('start', 'end' or numbers; None: the nodes and the element midpoints); a point on a node takes the
    element that starts there (the last element at the end), as these are element-wise fields, not continuous
    across nodes. "nodal" (equilibrium): ``nodal_section_forces`` at the nodes (``s`` must be None), with the
    model's loads times ``load_factor`` (the factor at which q is in equilibrium). Several requests for one
    state: ``Resultants`` computes each value once."""
    return Resultants(model, q).section_forces(beam, s, method, load_factor)


class Resultants:
    """The section forces of one state q of a model, each computed once: per beam, the evaluator's values at every
    local element coordinate asked for so far (a later request evaluates only coordinates not seen yet: the VTK
    samples, the PNG and result.json of a scene run sample the same nodes and midpoints), and the nodal
    equilibrium values per load factor. ``holds(q)``: whether it is the state asked about."""

    def __init__(self, model, q: np.ndarray) -> None:
        self.model = model
        self.q = np.array(model.check_state(q), dtype=float, copy=True)
        self._points: dict[str, dict[float, tuple[np.ndarray, np.ndarray]]] = {}
        self._nodal: dict[tuple[str, float], SectionForces] = {}

    def holds(self, q) -> bool:
        q = np.asarray(q)
        return q.shape == self.q.shape and bool(np.array_equal(q, self.q))

    def _at(self, b, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """F (nel, m, 6) and frames A (nel, m, 3, 3) at the local coordinates ``keys`` (m,) of every element."""
        cache = self._points.setdefault(b.name, {})
        keys = [float(k) for k in keys]
        missing = sorted({k for k in keys if k not in cache})
        if missing:
            qe = self.q[self.model.discretization(b).element_dofs]
            F6, A = evaluator_section_forces(self.model, b, qe, np.array(missing))
            for i, k in enumerate(missing):
                cache[k] = (F6[:, i], A[:, i])
        return np.stack([cache[k][0] for k in keys], axis=1), np.stack([cache[k][1] for k in keys], axis=1)

    def section_forces(self, beam, s=None, method: str = "stress", load_factor: float = 1.0) -> SectionForces:
        """``section_forces`` of this state (the module function's arguments)."""
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        if method == "nodal":
            if s is not None:
                raise ValueError("method='nodal' gives the section forces at the nodes: pass s=None")
            return self.nodal(beam, load_factor)
        b = self.model.beam(beam)
        if s is None:
            s_arr = default_stations(b)
        else:
            s_arr = np.array([b.arc_length(v, "s") for v in np.atleast_1d(np.asarray(s, dtype=object))], dtype=float)
        e, xi, _ = b.locate(s_arr)
        # one evaluator call per distinct local coordinate (a uniform sampling has a few)
        keys, inverse = np.unique(np.round(xi, 14), return_inverse=True)
        F6, A = self._at(b, keys)
        F = F6[e, inverse.reshape(-1)]
        frame = A[e, inverse.reshape(-1)]
        return SectionForces(b.name, s_arr, *(F[:, k].copy() for k in range(6)), frame=frame,
                             elastic=self.model.elastic)

    def nodal(self, beam, load_factor: float = 1.0) -> SectionForces:
        """``nodal_section_forces`` of this state (kept per beam and load factor)."""
        b = self.model.beam(beam)
        key = (b.name, float(load_factor))
        if key not in self._nodal:
            self._nodal[key] = _nodal(self.model, self.q, b, float(load_factor), self._at(b, np.array([0.0, 1.0]))[1])
        return self._nodal[key]


def element_loads(model, beam, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The model's external generalized loads of each element of a beam, (nel, nd): the element blocks of the
    model's own load items (``Model.loads``, ``ancf_fem.fe.loads``: gravity and line loads on every element, the
    point forces and moments on the element ``Beam.shape_at`` assigns them to) at state q; and, separately, the
    point loads sitting on the beam's end node (their part of the first array), (nd,)."""
    b = model.beam(beam)
    f = np.zeros((b.elements, b.family.element_dofs))
    at_end = np.zeros(b.family.element_dofs)
    q = np.asarray(q)
    for load in model.loads:
        if load.beam is not b:
            continue
        e, F = load.force(q)
        np.add.at(f, e, F)
        if load.s is not None and abs(load.s - b.s_nodes[-1]) <= 1e-12 * b.length:
            at_end += F.sum(axis=0)
    return f, at_end


def _moment_of(v: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Moment sum_k v_k x g_k of generalized forces g on the gradient vectors v (their virtual work under a
    rigid rotation), (..., nvec, 3) without the position vector."""
    return np.sum(np.cross(v[..., 1:, :], g[..., 1:, :]), axis=-2)


def nodal_section_forces(model, q: np.ndarray, beam, load_factor: float = 1.0) -> SectionForces:
    """Section forces at the nodes of a beam by equilibrium of the elements (member end forces): the force
    and moment (about the node) that the part beyond node i exerts through the node, from the generalized
    internal force of the element starting there minus its own external load, -(dU_e/dq_A - f_e,A); at the
    end node, the element ending there, dU_e/dq_B - f_e,B plus the point loads on the end. Point loads at a
    node count as beyond the cut; support reactions and joint forces at an interior node as before it (they
    act on the node, not on the element after it); at the end node everything there is beyond. This is exact statics of the discrete model for any element energy (its
    translation and rotation invariance): at every node the values balance the loads beyond, in the
    deformed configuration, to the solver's tolerance. The loads are the model's times ``load_factor``, the
    factor at which q is an equilibrium state (1 for solve_static's result, the last path factor for
    solve_arclength's)."""
    return Resultants(model, q).nodal(beam, load_factor)


def _nodal(model, q: np.ndarray, b, load_factor: float, A: np.ndarray) -> SectionForces:
    """nodal_section_forces of beam b in the checked state q, with the section frames A (nel, 2, 3, 3) at the
    element ends."""
    d = model.discretization(b)
    fam = b.family
    qe = np.asarray(q)[d.element_dofs]
    _, R, _ = model.evaluator(d.beam)(qe, 1)
    f, at_end = element_loads(model, b, q)
    f, at_end = load_factor * f, load_factor * at_end
    g = (R - f).reshape(b.elements, 2, fam.nvec, 3)           # (element, node A/B, vector, component)
    v = qe.reshape(b.elements, 2, fam.nvec, 3)
    end = g[-1, 1] + at_end.reshape(2, fam.nvec, 3)[1]
    force = np.concatenate([-g[:, 0, 0], end[None, 0]])
    moment = np.concatenate([-_moment_of(v[:, 0], g[:, 0]), _moment_of(v[-1, 1], end)[None]])
    frame = np.concatenate([A[:, 0], A[-1:, 1]])
    F = np.concatenate([np.einsum("mki,mk->mi", frame, force), np.einsum("mki,mk->mi", frame, moment)], axis=1)
    return SectionForces(b.name, b.s_nodes.copy(), *(F[:, k].copy() for k in range(6)), frame=frame,
                         elastic=model.elastic)


def of_state(model, q: np.ndarray, forces: "Resultants | None" = None) -> "Resultants":
    """``forces`` where it holds the state q, else the Resultants of q."""
    return forces if forces is not None and forces.model is model and forces.holds(q) else Resultants(model, q)


def sample_fields(model, q: np.ndarray, beam, s: np.ndarray, outline_points: int = 32,
                  forces: Resultants | None = None):
    """VTK fields at stations s of a beam: (line fields (n,) or (n, 3), surface fields (n, outline_points)),
    or None where the elastic model's evaluator has no section forces. Line: axial_force, shear_force (|Q|)
    with shear_force_n, shear_force_b (Q2, Q3), torque, bending_moment (|M_b|) with bending_moment_n,
    bending_moment_b (M2, M3), section_force and section_moment (global vectors), von_mises_max; surface:
    axial_stress, shear_stress, von_mises. ``forces``: the state's Resultants (each value computed once)."""
    from .fibre_stress import fibre_stresses

    sf = of_state(model, q, forces).section_forces(beam, s)
    st = fibre_stresses(sf, model.beam(beam).section, outline_points)
    line = {"axial_force": sf.N, "shear_force": sf.shear_force, "shear_force_n": sf.Q2, "shear_force_b": sf.Q3,
            "torque": sf.T, "bending_moment": sf.bending_moment, "bending_moment_n": sf.M2,
            "bending_moment_b": sf.M3, "section_force": sf.force, "section_moment": sf.moment,
            "von_mises_max": st.von_mises_max}
    return line, {"axial_stress": st.axial, "shear_stress": st.shear, "von_mises": st.von_mises}


def json_entry(model, q: np.ndarray, beam, per_element: int = 2, units: str | None = None,
               load_factor: float | None = None, forces: Resultants | None = None) -> dict | None:
    """The section forces and peak fibre stresses of a beam for result.json: arrays at the nodes and element
    midpoints (method 'stress'), with their units, and, for a state in equilibrium with the loads times
    ``load_factor`` (not None), the nodal equilibrium values (method 'nodal', same units); None where the
    elastic model's evaluator has no section forces. ``forces``: the state's Resultants."""
    from .fibre_stress import fibre_stresses

    b = model.beam(beam)
    forces = of_state(model, q, forces)
    sf = forces.section_forces(b, default_stations(b, per_element))
    st = fibre_stresses(sf, b.section)
    stress_units = unit_names(units, {"axial_max": "stress", "shear_max": "stress", "von_mises_max": "stress"})
    out = {"section_forces": {**{k: v for k, v in sf.as_dict().items() if k != "units"},
                              "units": unit_names(units, {k: UNITS[k] for k in ("s",) + NAMES})}}
    if load_factor is not None:
        nodal = forces.nodal(b, load_factor)
        out["section_forces_nodal"] = {k: v for k, v in nodal.as_dict().items() if k != "units"}
    out["stress"] = {"s": sf.s, "axial_max": st.axial_max, "shear_max": st.shear_max,
                     "von_mises_max": st.von_mises_max, "units": stress_units}
    return out
